r"""The paper's benchmark: four figure-eights in front of the PUMA 560, 9 states each.

The paper (section 4) used "four trajectories whose pathways approximately describe an eight in
3D Euclidean space ... each trajectory containing 9 states", with "a repeated (crossing) via
point". Its figures do not give the coordinates, so these four are our reconstruction, chosen
to differ in plane and shape:

===========================  ===================================================  ==========
name                         path of the end-effector (base frame, metres)        plane
===========================  ===================================================  ==========
``vertical_gerono``          Gerono lemniscate, lobes left/right                  y-z
``horizontal_bernoulli``     Bernoulli lemniscate, lobes left/right               x-y
``sagittal_gerono``          Gerono lemniscate, lobes up/down, reaching forward   x-z
``saddle_3d``                eight bent over a saddle (genuinely 3-D)             none
===========================  ===================================================  ==========

Each is sampled at u_k = 2 pi k / 8, k = 0..8, with the crossing at u = 0 and u = pi, so

- states 0, 4 and 8 are the crossing via point (state 8 closes the eight: last = first), with
  identical joint vectors: the crossing is solved once and reused;
- states 1, 2, 3 form one lobe and 5, 6, 7 the other: 7 distinct states.

The tool keeps the orientation of the toolbox's nominal pose ``qn`` (approach along +x). The
joint angles come from the toolbox's analytic ``ikine_a`` on one branch (``"ruf"``: right arm,
elbow up, the wrist branch that contains ``qn``), each angle moved by multiples of 2 pi to stay
inside the joint limits and continuous along the eight; ``ikine_a`` ignores the limits, so
every state is checked with the toolbox's ``islimit`` with a margin. That IK multiplies 4 x 4
transforms in BLAS, whose last bits depend on the CPU, so its result was computed once and is
shipped (:mod:`vqtam.robot.paths.eights_joints`; :func:`solve_eight` solves it again). The eights
move the first three joints by 15-45 degrees, so the two successors of the crossing are far
apart in joint space and a memory of one state cannot tell the lobes apart (the paper's Fig. 3b).

The eight itself, its states and the questions asked of them, is :class:`Eight`
(:mod:`vqtam.robot.paths.eight_states`); the curves before solving are
:mod:`vqtam.robot.paths.eight_shapes`. This module solves the four and ships them.
"""

from __future__ import annotations

import functools

import numpy as np

from ..._validation import check_choice
from .eight_shapes import _shape_parts as _shape_parts  # placement's import path
from .eight_shapes import _shapes
from .eight_states import _CROSSING, _N_CYCLE, IK_CONFIG, Eight

__all__ = [
    "EIGHT_NAMES",
    "IK_CONFIG",
    "Eight",
    "figure_eights",
    "get_eight",
    "solve_eight",
    "unwrap_into_limits",
]

#: Names of the four eights, in the order of :func:`figure_eights`.
EIGHT_NAMES = ("vertical_gerono", "horizontal_bernoulli", "sagittal_gerono", "saddle_3d")

_LIMIT_MARGIN = np.deg2rad(5.0)  # every state at least this far inside the joint limits


def unwrap_into_limits(q: np.ndarray, previous: np.ndarray, qlim: np.ndarray) -> np.ndarray:
    """Move each angle by multiples of 2 pi: inside the limits, nearest to ``previous``.

    Parameters
    ----------
    q, previous : ndarray, shape (n_joints,)
        Radians.
    qlim : ndarray, shape (2, n_joints)
        Joint limits, radians; the result keeps 5 deg inside them where it can.
    """
    from .ik import unwrap_angles

    lo, hi = qlim[0] + _LIMIT_MARGIN, qlim[1] - _LIMIT_MARGIN
    return unwrap_angles(q, previous, lo, hi, np.ones(len(q), dtype=bool))


def _ik_joints(cycle_points: np.ndarray, R: np.ndarray, robot) -> np.ndarray:
    """The 8 states of one cycle by the toolbox's ``ikine_a``, unwrapped into the limits."""
    from spatialmath import SE3

    from .analytic_ik import ikine_a_fixed

    qlim = np.array(robot.qlim, dtype=float)
    sol = ikine_a_fixed(robot, np.array([SE3.Rt(R, p).A for p in cycle_points]), IK_CONFIG)
    if not sol.success:
        raise RuntimeError(f"ikine_a failed ({sol.reason})")
    q = np.array(sol.q, dtype=float)
    prev = np.array(robot.qn, dtype=float)
    for k in range(_N_CYCLE):
        q[k] = unwrap_into_limits(q[k], prev, qlim)
        prev = q[k]
    return q


def _solve(name: str, description: str, cycle_points: np.ndarray, ik: bool = False) -> Eight:
    from ..plants.kinematics import ee_pose, ee_positions, puma560
    from .eights_joints import EIGHT_JOINTS

    robot = puma560()
    R = ee_pose(robot.qn, robot)[:3, :3]  # the toolbox's fkine runs in BLAS
    qlim = np.array(robot.qlim, dtype=float)
    cycle_points = cycle_points.copy()
    cycle_points[_CROSSING[1]] = cycle_points[_CROSSING[0]]
    if ik:
        try:
            q = _ik_joints(cycle_points, R, robot)
        except RuntimeError as exc:
            raise RuntimeError(f"eight {name!r}: {exc}") from None
    else:  # the same, computed once and shipped: the IK's last bits depend on the CPU's BLAS
        q = np.array(EIGHT_JOINTS[name][:_N_CYCLE], dtype=float)
    q[_CROSSING[1]] = q[_CROSSING[0]]  # one solution for the crossing, used twice
    joints = np.vstack([q, q[:1]])
    points = np.vstack([cycle_points, cycle_points[:1]])
    # the checks the tests repeat: FK, limits (toolbox islimit, with margin), continuity
    fk_err = np.abs(ee_positions(joints, robot) - points).max()
    inside = not any(any(robot.islimit(row)) for row in joints) and np.all(
        (joints >= qlim[0] + _LIMIT_MARGIN) & (joints <= qlim[1] - _LIMIT_MARGIN)
    )
    jump = np.abs(np.diff(joints, axis=0)).max()
    if fk_err > 1e-9 or not inside or jump > np.deg2rad(60.0):
        raise RuntimeError(
            f"eight {name!r} is not valid: FK error {fk_err:.2e} m, inside limits {inside}, "
            f"largest joint step {np.rad2deg(jump):.1f} deg"
        )
    for arr in (joints, points, R):
        arr.flags.writeable = False
    return Eight(name, description, joints, points, R)


def solve_eight(name: str) -> Eight:
    """The eight ``name`` solved afresh by the toolbox's ``ikine_a`` (not the shipped joints).

    :func:`figure_eights` gives the joints of :mod:`vqtam.robot.paths.eights_joints`, this very
    computation done once: ``ikine_a`` multiplies transforms in BLAS, so its last bits depend on
    the CPU. The two agree within 1e-12 rad (``tests/test_robot_eights.py``).
    """
    check_choice(name, "eight", EIGHT_NAMES)
    desc, pts = _shapes()[name]
    return _solve(name, desc, pts, ik=True)


@functools.lru_cache(maxsize=1)
def figure_eights() -> tuple[Eight, ...]:
    """The four figure-eights of the benchmark (see the module docstring).

    Returns
    -------
    tuple of Eight
        In the order of :data:`EIGHT_NAMES`; the joints are the analytic IK's, shipped in
        :mod:`vqtam.robot.paths.eights_joints` (:func:`solve_eight` solves them again).

    Examples
    --------
    >>> from vqtam.robot import figure_eights
    >>> [e.name for e in figure_eights()]
    ['vertical_gerono', 'horizontal_bernoulli', 'sagittal_gerono', 'saddle_3d']
    >>> figure_eights()[0].joints.shape
    (9, 6)
    """
    return tuple(_solve(name, desc, pts) for name, (desc, pts) in _shapes().items())


def get_eight(name: str) -> Eight:
    """The eight called ``name`` (one of :data:`EIGHT_NAMES`)."""
    check_choice(name, "eight", EIGHT_NAMES)
    return figure_eights()[EIGHT_NAMES.index(name)]


def _write_joints_module() -> None:  # pragma: no cover - a generator run by hand
    """Print :mod:`vqtam.robot.paths.eights_joints` with the joints solved again."""
    import inspect
    import sys

    from . import eights_joints

    text = inspect.getsource(eights_joints)
    head, _, rest = text.partition("EIGHT_JOINTS: dict")
    tail = rest[rest.index("\n}\n") + 3 :]
    rows = ["EIGHT_JOINTS: dict[str, tuple[tuple[float, ...], ...]] = {"]
    for name in EIGHT_NAMES:
        rows.append(f'    "{name}": (')
        rows.extend(
            "        (" + ", ".join(repr(float(v)) for v in r) + "),"
            for r in solve_eight(name).joints
        )
        rows.append("    ),")
    sys.stdout.write(head + "\n".join(rows) + "\n}\n" + tail)


if __name__ == "__main__":
    _write_joints_module()
