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
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ..._validation import check_array, check_choice, check_real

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

_N_CYCLE = 8  # states of one period; the ninth closes it
_CROSSING = (0, 4)
_LOBES = ((1, 2, 3), (5, 6, 7))
_LIMIT_MARGIN = np.deg2rad(5.0)  # every state at least this far inside the joint limits
#: The PUMA 560 arm configuration every eight is solved on (``ikine_a``: right, up, flip).
IK_CONFIG = "ruf"


def _gerono(u: np.ndarray) -> np.ndarray:
    """Gerono lemniscate (sin u, sin u cos u): crossing at u = 0, pi; unit half-width."""
    return np.column_stack([np.sin(u), np.sin(u) * np.cos(u)])


def _bernoulli(u: np.ndarray) -> np.ndarray:
    """Bernoulli lemniscate with the crossing at u = 0, pi; unit half-width."""
    d = 1.0 + np.cos(u) ** 2
    return np.column_stack([np.sin(u) / d, np.sin(u) * np.cos(u) / d])


def _shape_parts() -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """name -> (description, centre (3,), offsets (8, 3)): the eights before placement.

    The centre is where the PUMA's eights lie (base frame, metres); the offsets are the
    shape, with the crossing (offset row 0) at zero, so a placed eight starts where the arm is.
    """
    u = 2.0 * np.pi * np.arange(_N_CYCLE) / _N_CYCLE
    g, b = _gerono(u), _bernoulli(u)
    zero = np.zeros(_N_CYCLE)
    return {
        "vertical_gerono": (
            "Gerono lemniscate in the vertical y-z plane facing the robot, 0.40 m wide, "
            "0.30 m tall, lobes left and right",
            np.array([0.55, -0.15, 0.45]),
            np.column_stack([zero, 0.20 * g[:, 0], 0.30 * g[:, 1]]),
        ),
        "horizontal_bernoulli": (
            "Bernoulli lemniscate in the horizontal x-y plane, 0.60 m wide, lobes left and right",
            np.array([0.55, -0.15, 0.50]),
            np.column_stack([0.45 * b[:, 1], 0.30 * b[:, 0], zero]),
        ),
        "sagittal_gerono": (
            "Gerono lemniscate in the sagittal x-z plane, 0.40 m tall, lobes up and down, "
            "reaching 0.12 m forward and back",
            np.array([0.52, -0.15, 0.50]),
            np.column_stack([0.24 * g[:, 1], zero, 0.20 * g[:, 0]]),
        ),
        "saddle_3d": (
            "eight on a saddle: Gerono lemniscate in y-z, 0.44 m wide, whose lobes bend 0.16 m "
            "toward the robot (x varies as cos 2u): no plane contains it",
            np.array([0.55, -0.15, 0.45]),
            np.column_stack([0.08 * (np.cos(2 * u) - 1.0), 0.22 * g[:, 0], 0.26 * g[:, 1]]),
        ),
    }


def _shapes() -> dict[str, tuple[str, np.ndarray]]:
    """name -> (description, the PUMA eight's 8 points (8, 3), metres)."""
    return {name: (d, c + off) for name, (d, c, off) in _shape_parts().items()}


@dataclass(frozen=True, eq=False)
class Eight:
    """One closed figure-eight: 9 states, states 0, 4 and 8 the crossing via point.

    Attributes
    ----------
    name : str
    description : str
    joints : ndarray, shape (9, n_joints)
        Joint angles of the states, radians (read-only); row 8 equals row 0 and row 4.
    points : ndarray, shape (9, 3)
        End-effector positions of the states, metres, base frame (read-only).
    rotation : ndarray, shape (3, 3)
        The tool orientation kept along the eight.
    config : str
        How the joints were solved: the ``ikine_a`` branch (the PUMA benchmark) or
        ``"ikine_LM"`` (an eight placed on another arm, :func:`vqtam.robot.place_eight`).
    crossing : tuple of int
        Indices of the crossing state within one period, (0, 4).
    lobes : tuple of tuple of int
        The states of each lobe, ((1, 2, 3), (5, 6, 7)).
    robot : str
        The arm the joints are for (a name of :func:`vqtam.robot.plants.arms.resolve_arm`).
    scale : float
        Size of the eight relative to the benchmark's (1 for the PUMA's four).
    """

    name: str
    description: str
    joints: np.ndarray
    points: np.ndarray
    rotation: np.ndarray
    config: str = IK_CONFIG
    crossing: tuple[int, int] = _CROSSING
    lobes: tuple[tuple[int, ...], ...] = field(default=_LOBES)
    robot: str = "Puma560"
    scale: float = 1.0

    def __repr__(self) -> str:
        on = "" if self.robot == "Puma560" and self.scale == 1.0 else f" on {self.robot}"
        return f"Eight({self.name!r}{on}, 9 states, joint spans {self.span_text()})"

    def span_text(self, prismatic=None) -> str:
        """How far each joint moves, for people (deg; mm on a prismatic joint, ``prismatic``
        default the arm's): :func:`vqtam.robot.plants.joint_units.format_spans`."""
        from ..plants.joint_units import format_spans, prismatic_joints

        if prismatic is None and self.robot != "Puma560":
            from ..plants.arms import resolve_arm

            prismatic = prismatic_joints(resolve_arm(self.robot), self.joints.shape[1])
        return format_spans(np.ptp(self.joints, axis=0), prismatic)

    @property
    def n_states(self) -> int:
        """9: the states including the closing repeat."""
        return len(self.joints)

    @property
    def cycle(self) -> np.ndarray:
        """The 8 states of one period, shape (8, n_joints) (the closing repeat dropped)."""
        return self.joints[:-1]

    @property
    def distinct_states(self) -> tuple[int, ...]:
        """Indices of the 7 distinct states, (0, 1, 2, 3, 5, 6, 7); 0 is the crossing."""
        return tuple(k for k in range(_N_CYCLE) if k != self.crossing[1])

    def visited(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Which distinct states a path passes.

        Parameters
        ----------
        path : array_like, shape (n_steps, n_joints)
            Joint angles, radians (e.g. the measured states of a reproduction).
        tol : float, default=3 deg (in radians)
            A state counts as visited when some row of ``path`` is within ``tol`` of it
            (Euclidean norm over the joints).

        Returns
        -------
        tuple of int
            Sorted indices among :attr:`distinct_states`.
        """
        p = check_array(path, "path", ndim=2, n_cols=self.joints.shape[1])
        tol = check_real(tol, "tol", low=0.0, low_open=True)
        d = np.linalg.norm(p[:, None, :] - self.cycle[None, :, :], axis=2).min(axis=0)
        return tuple(k for k in self.distinct_states if d[k] <= tol)

    def reproduced(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Which distinct states a path reaches *in the eight's order*.

        State s_j counts when two consecutive rows of ``path`` are within ``tol`` of s_{j-1}
        and of s_j (its predecessor on the eight, wrapping round; the crossing has two
        predecessors, states 3 and 7). This is the temporal order the paper's memory is
        about: a path that reaches a state from anywhere else does not reproduce it.

        Parameters
        ----------
        path : array_like, shape (n_steps, n_joints)
            Joint angles, radians, including the start (e.g.
            ``log.trajectory(include_start=True)``).
        tol : float, default=3 deg (in radians)

        Returns
        -------
        tuple of int
            Sorted indices among :attr:`distinct_states` (0 for the crossing).
        """
        p = check_array(path, "path", ndim=2, n_cols=self.joints.shape[1])
        tol = check_real(tol, "tol", low=0.0, low_open=True)
        near = np.linalg.norm(p[:, None, :] - self.cycle[None, :, :], axis=2) <= tol
        hits = set()
        for j in range(_N_CYCLE):
            if np.any(near[1:, j] & near[:-1, (j - 1) % _N_CYCLE]):
                hits.add(self.crossing[0] if j == self.crossing[1] else j)
        return tuple(sorted(hits))

    def lobes_visited(self, path, tol: float = np.deg2rad(3.0)) -> tuple[int, ...]:
        """Indices (0, 1) of the lobes in which ``path`` visits at least one state."""
        seen = set(self.visited(path, tol))
        return tuple(i for i, lobe in enumerate(self.lobes) if seen & set(lobe))

    def desired(self, n_steps: int, start: int = 0) -> np.ndarray:
        """The states a reproduction started at state ``start`` should produce.

        Returns
        -------
        ndarray, shape (n_steps, n_joints)
            States start + 1, start + 2, ... going round the eight as often as needed.
        """
        idx = (start + 1 + np.arange(n_steps)) % _N_CYCLE
        return self.cycle[idx]

    def dense(
        self,
        dt: float = 1e-3,
        segment_time: float = 1.0,
        method: str = "jtraj",
        tacc: float = 0.2,
    ) -> np.ndarray:
        """The eight at control rate, by the toolbox's trajectory generators (their fixed-order
        twins of :mod:`vqtam.robot.paths.quintic`, the same on every machine).

        Parameters
        ----------
        dt : float, default=1e-3
            Sample time, seconds (1 kHz).
        segment_time : float, default=1.0
            Time from one state to the next, seconds.
        method : {"jtraj", "mstraj"}
            ``"jtraj"``: a quintic from each state to the next, at rest at every state (passes
            every state exactly). ``"mstraj"``: one continuous multi-segment motion with
            parabolic blends of ``tacc`` seconds (cuts the corners, does not stop).
        tacc : float, default=0.2
            Blend time of ``"mstraj"``, seconds.

        Returns
        -------
        ndarray, shape (n_samples, n_joints)
            Radians; closed (the last sample equals the first state). With ``"jtraj"``,
            rows k * round(segment_time / dt) are the 9 states.
        """
        from .quintic import jtraj, mstraj

        check_choice(method, "method", ("jtraj", "mstraj"))
        dt = check_real(dt, "dt", low=0.0, low_open=True)
        segment_time = check_real(segment_time, "segment_time", low=dt)
        if method == "jtraj":
            n = max(2, round(segment_time / dt))
            t = np.arange(n + 1) * dt
            parts = [self.joints[0][None, :]]
            for a, b in zip(self.joints[:-1], self.joints[1:], strict=True):
                parts.append(jtraj(a, b, t).q[1:])
            return np.vstack(parts)
        tacc = check_real(tacc, "tacc", low=0.0, high=segment_time)
        traj = mstraj(
            self.joints[1:], dt, tacc, [segment_time] * (self.n_states - 1), self.joints[0]
        )
        q = np.vstack([self.joints[0][None, :], traj.q])
        q[-1] = self.joints[0]
        return q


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
