"""Joint states for a Cartesian path on any arm, by the toolbox's numerical IK (``ikine_LM``).

The figure-eights placed in an arm's workspace (:func:`vqtam.robot.paths.placement.place_eight`)
and
the Cartesian via points of ``vqtam teach --via`` go through :func:`ik_path`: each pose is
solved by the toolbox's Levenberg-Marquardt solver (``ikine_LM``, joint limits on) starting
from the previous state, so consecutive states stay close in joint space, and every solution is
checked:

- forward kinematics back to the pose (position within ``1e-6`` m);
- every joint at least ``limit_margin`` inside the limits (5 deg by default, so the supervisor's
  2 deg margin never trips on a taught state);
- no joint moves more than ``max_step`` (60 deg) from one state to the next.

A pose that fails any check raises :class:`UnreachableError` (a ``ValueError``) naming the
point: its index, its coordinates and why.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import check_array, check_real
from ..plants.arms import arm_name, joint_limits, nominal_pose, resolve_arm
from ..plants.joint_units import format_joint, per_joint, prismatic_joints

__all__ = ["UnreachableError", "ik_path", "unwrap_angles"]

_POSITION_TOL = 1e-6  # m


class UnreachableError(ValueError):
    """A Cartesian point the arm cannot reach within its limits (names the point)."""


def unwrap_angles(q: np.ndarray, previous: np.ndarray, lo, hi, revolute) -> np.ndarray:
    """Move revolute angles by multiples of 2 pi: inside [lo, hi], nearest ``previous``.

    Parameters
    ----------
    q, previous : ndarray, shape (n_joints,)
        Radians.
    lo, hi : ndarray, shape (n_joints,)
        Bounds, radians.
    revolute : ndarray of bool, shape (n_joints,)
        Which joints are angles (prismatic ones are left alone).
    """
    out = q.copy()
    for j in np.flatnonzero(revolute):
        cands = q[j] + 2.0 * np.pi * np.arange(-2, 3)
        ok = cands[(cands >= lo[j]) & (cands <= hi[j])]
        if ok.size:
            out[j] = ok[np.argmin(np.abs(ok - previous[j]))]
    return out


def ik_path(
    robot: Any,
    points,
    rotations=None,
    *,
    q0=None,
    limit_margin: float = np.deg2rad(5.0),
    max_step: float = np.deg2rad(60.0),
    what: str = "via point",
    seed: int = 0,
) -> np.ndarray:
    """Joint states reaching each Cartesian point in turn, continuous in joint space.

    Parameters
    ----------
    robot : str or roboticstoolbox robot
        The arm (:func:`vqtam.robot.plants.arms.resolve_arm`).
    points : array_like, shape (n_points, 3)
        Tool positions, metres, base frame.
    rotations : array_like, shape (3, 3) or (n_points, 3, 3), optional
        Tool orientations; default the orientation at ``q0`` for every point.
    q0 : array_like, shape (n_joints,), optional
        Where the search starts (the state before the first point), radians; default the
        arm's working pose (:func:`vqtam.robot.plants.arms.nominal_pose`).
    limit_margin : float, default=5 deg (in radians)
        Every state at least this far inside the joint limits (a prismatic joint: the same
        number in mm, :func:`vqtam.robot.plants.joint_units.per_joint`).
    max_step : float, default=60 deg (in radians)
        Largest joint move between consecutive states (and from ``q0`` to the first); a
        prismatic joint: the same number in mm.
    what : str
        What a point is called in errors ("via point", "state of eight 'saddle_3d'").
    seed : int
        Seed of the solver's random restarts (deterministic results).

    Returns
    -------
    ndarray, shape (n_points, n_joints)
        Radians.

    Raises
    ------
    UnreachableError
        A point that cannot be reached: index, coordinates and the failed check.
    ValueError
        Malformed points or rotations.
    """
    from spatialmath import SE3

    model = resolve_arm(robot)
    pts = check_array(points, "points", ndim=2, n_cols=3)
    limit_margin = check_real(limit_margin, "limit_margin", low=0.0)
    max_step = check_real(max_step, "max_step", low=0.0, low_open=True)
    lo, hi = joint_limits(model)
    pris = prismatic_joints(model, model.n)  # margins and steps: X deg, or X mm on a slider
    margin = np.minimum(per_joint(limit_margin, pris), (hi - lo) / 4.0)
    step_bound = per_joint(max_step, pris)
    inner_lo, inner_hi = lo + margin, hi - margin
    prev = nominal_pose(model) if q0 is None else check_array(q0, "q0", ndim=1)
    if prev.shape != (model.n,):
        raise ValueError(f"q0 must have shape ({model.n},), got an array of shape {prev.shape}")
    if rotations is None:
        rots = np.repeat(np.asarray(model.fkine(prev).R, dtype=float)[None], len(pts), axis=0)
    else:
        rots = check_array(rotations, "rotations", ndim=(2, 3))
        rots = np.broadcast_to(rots, (len(pts), 3, 3)) if rots.ndim == 2 else rots
        if rots.shape != (len(pts), 3, 3):
            raise ValueError(
                f"rotations must have shape (3, 3) or ({len(pts)}, 3, 3), got {rots.shape}"
            )
    revolute = np.array([bool(getattr(link, "isrevolute", True)) for link in _joints(model)])
    name = arm_name(model)
    out = np.empty((len(pts), model.n))
    for k, (p, R) in enumerate(zip(pts, rots, strict=True)):
        x, y, z = np.round(p, 3) + 0.0  # no "-0.000" in messages
        where = f"{what} {k} ({x:.3f}, {y:.3f}, {z:.3f}) m"
        target = SE3.Rt(R, p, check=False)
        sol = model.ikine_LM(
            target, q0=prev, joint_limits=True, seed=seed + k, slimit=60, ilimit=100, tol=1e-14
        )
        if not sol.success:
            raise UnreachableError(
                f"{where} is out of reach of the {name}: the toolbox's ikine_LM found no joint "
                f"solution inside the joint limits ({sol.reason or 'no convergence'})"
            )
        q = unwrap_angles(np.asarray(sol.q, dtype=float), prev, inner_lo, inner_hi, revolute)
        err = float(np.linalg.norm(np.asarray(model.fkine(q).t) - p))
        bad = np.flatnonzero((q < inner_lo) | (q > inner_hi))
        if err > _POSITION_TOL:
            raise UnreachableError(
                f"{where} is out of reach of the {name}: the IK solution misses it by "
                f"{err * 1e3:.2f} mm"
            )
        if bad.size:
            j, pj = bad[0], bool(pris[bad[0]])
            raise UnreachableError(
                f"{where} is out of reach of the {name} within its joint limits: joint {j + 1} "
                f"would be at {format_joint(q[j], pj, 1)}, limits [{format_joint(lo[j], pj, 1)}"
                f", {format_joint(hi[j], pj, 1)}] with a {format_joint(margin[j], pj, 0)} margin"
            )
        jump = np.abs(q - prev)
        over = np.flatnonzero(jump > step_bound)
        if over.size:
            j = int(over[np.argmax(jump[over] / step_bound[over])])
            pj = bool(pris[j])
            raise UnreachableError(
                f"{where} is not reachable continuously on the {name}: joint {j + 1} would "
                f"move {format_joint(jump[j], pj, 1)} from the previous state (at most "
                f"{format_joint(step_bound[j], pj, 0)})"
            )
        out[k] = prev = q
    return out


def _joints(model: Any) -> list:
    links = list(getattr(model, "links", ()))
    joints = [link for link in links if getattr(link, "isjoint", True)]
    return joints if len(joints) == model.n else [None] * model.n
