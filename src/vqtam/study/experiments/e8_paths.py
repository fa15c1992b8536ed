r"""E8's trajectories: closed paths that pass a stretch of L states twice, and their scoring.

A closed end-effector path in a plane: the stretch c_1 .. c_L (a straight segment of L states,
``spacing`` metres apart), then lobe A (``lobe_states`` states on a half-ellipse to one side,
from beyond c_L back to before c_1), the stretch again, then lobe B (the mirror image). L = 1
is a figure-eight whose crossing is c_1. One period has P = 2 (L + M) states; the stretch
states are solved once and reused, so their joint vectors repeat exactly. The joint angles
come from the toolbox's analytic ``ikine_a`` on the branch of :mod:`vqtam.robot.paths.eights`,
moved
into the joint limits with that module's helper, and are checked as the eights are (forward
kinematics, limits with margin, largest joint step). :data:`GEOMETRIES` holds three planes
(defined with E8's settings, :mod:`vqtam.study.settings_beyond`).
:func:`reproduces` scores closed-loop setpoints against the taught states.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..._validation import check_int
from ..runner.protocol import ORDER_TOLERANCE_FRACTION
from ..settings_beyond import GEOMETRIES

__all__ = ["GEOMETRIES", "StretchTrajectory", "reproduces", "stretch_trajectory"]

_LIMIT_MARGIN = np.deg2rad(5.0)
_MAX_JOINT_STEP = np.deg2rad(60.0)


@dataclass(frozen=True)
class StretchTrajectory:
    """A closed trajectory that passes a stretch of ``stretch`` states twice.

    Attributes
    ----------
    geometry : str
    stretch : int
        L, states of the repeated stretch.
    joints : ndarray, shape (P + 1, 6)
        Joint angles, radians, closed (last row = first); rows 0 .. L - 1 and
        L + M .. 2L + M - 1 are the stretch, identical.
    points : ndarray, shape (P + 1, 3)
        End-effector positions, metres.
    """

    geometry: str
    stretch: int
    joints: np.ndarray
    points: np.ndarray

    @property
    def period(self) -> int:
        """P, states of one period."""
        return len(self.joints) - 1

    @property
    def cycle(self) -> np.ndarray:
        """The P states of one period, shape (P, 6)."""
        return self.joints[:-1]

    @property
    def predicted_memory(self) -> int:
        """The paper's argument generalised: L + 1."""
        return self.stretch + 1

    def tolerance(self) -> float:
        """ORDER_TOLERANCE_FRACTION of the smallest distance between distinct states, rad."""
        c = self.cycle
        d = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)
        return float(ORDER_TOLERANCE_FRACTION * d[d > 1e-12].min())


def _path_points(stretch: int, geometry: str, lobe_states: int, spacing: float, width: float):
    """End-effector positions of one period, shape (2 (L + M), 3), metres."""
    centre, u, v = (np.asarray(a, dtype=float) for a in GEOMETRIES[geometry])
    L, M = stretch, lobe_states
    along = (np.arange(L) - (L - 1) / 2.0) * spacing
    reach = (L - 1) / 2.0 * spacing + spacing  # the lobes start one spacing beyond the stretch
    phi = np.pi * np.arange(1, M + 1) / (M + 1)
    lobe = np.outer(reach * np.cos(phi), u)  # from beyond c_L round to before c_1
    side = np.outer(width * np.sin(phi), v)
    seg = np.outer(along, u)
    return centre + np.vstack([seg, lobe - side, seg, lobe + side])


@functools.lru_cache(maxsize=64)
def stretch_trajectory(
    stretch: int,
    geometry: str = "vertical",
    lobe_states: int = 3,
    spacing: float = 0.09,
    lobe_width: float = 0.25,
) -> StretchTrajectory:
    """The trajectory of E8 with a stretch of ``stretch`` states (see the module docstring).

    Raises
    ------
    ValueError
        An unknown geometry; RuntimeError when the IK fails or a state leaves the limits.
    """
    from spatialmath import SE3

    from ...robot.paths.analytic_ik import ikine_a_fixed
    from ...robot.paths.eights import IK_CONFIG, unwrap_into_limits
    from ...robot.plants.kinematics import ee_pose, ee_positions, puma560

    L = check_int(stretch, "stretch", minimum=1)
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {sorted(GEOMETRIES)}, got {geometry!r}")
    pts = _path_points(L, geometry, lobe_states, spacing, lobe_width)
    robot = puma560()
    rot = ee_pose(robot.qn, robot)[:3, :3]  # fkine and ikine_a multiply in BLAS: fixed order
    qlim = np.array(robot.qlim, dtype=float)
    sol = ikine_a_fixed(robot, np.array([SE3.Rt(rot, p).A for p in pts]), IK_CONFIG)
    if not sol.success:
        raise RuntimeError(f"E8 {geometry} L={L}: ikine_a failed ({sol.reason})")
    q = np.array(sol.q, dtype=float)
    prev = np.array(robot.qn, dtype=float)
    for k in range(len(q)):
        q[k] = unwrap_into_limits(q[k], prev, qlim)
        prev = q[k]
    second = L + lobe_states
    q[second : second + L] = q[:L]  # the stretch solved once, passed twice
    joints = np.vstack([q, q[:1]])
    points = np.vstack([pts, pts[:1]])
    fk_err = np.abs(ee_positions(joints, robot) - points).max()
    inside = np.all((joints >= qlim[0] + _LIMIT_MARGIN) & (joints <= qlim[1] - _LIMIT_MARGIN))
    jump = np.abs(np.diff(joints, axis=0)).max()
    if fk_err > 1e-9 or not inside or jump > _MAX_JOINT_STEP:
        raise RuntimeError(
            f"E8 {geometry} L={L} is not valid: FK error {fk_err:.2e} m, inside limits "
            f"{bool(inside)}, largest joint step {np.rad2deg(jump):.1f} deg"
        )
    for arr in (joints, points):
        arr.flags.writeable = False
    return StretchTrajectory(geometry, L, joints, points)


def reproduces(setpoints: np.ndarray, taught: np.ndarray, tol: float) -> tuple[bool, bool, float]:
    """Whether closed-loop setpoints follow the taught trajectory from c_1, and their largest
    error.

    Parameters
    ----------
    setpoints : ndarray, shape (n, 6)
        Radians; setpoint k should be recorded state (k + 1) mod P.
    taught : ndarray, shape (P + 1, 6)
        The recorded (taught) states, closed, radians: what the model learned.
    tol : float
        Radians.

    Returns
    -------
    in_order : bool
        Every setpoint is nearer the state it should be than any other distinct state: the
        order is reproduced (the question of the memory), however accurately.
    reproduced : bool
        In order, and every setpoint within ``tol`` of its state.
    max_error : float
        Radians (Euclidean over the joints).
    """
    n, period = len(setpoints), len(taught) - 1
    if n == 0:
        return False, False, float("nan")
    want = (np.arange(n) + 1) % period
    cycle = taught[:-1]
    d = np.linalg.norm(setpoints[:, None, :] - cycle[None, :, :], axis=2)
    err = d[np.arange(n), want]
    # a repeated state sits in two rows of the cycle: compare with its nearest *other* state
    same = np.linalg.norm(cycle[want][:, None, :] - cycle[None, :, :], axis=2) <= 1e-12
    other = np.where(same, np.inf, d).min(axis=1)
    in_order = bool(np.all(err < other))
    return in_order, bool(in_order and np.all(err <= tol)), float(err.max())
