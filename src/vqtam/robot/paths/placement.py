"""The figure-eight benchmark placed in any arm's workspace.

The PUMA 560's four eights (:func:`vqtam.robot.figure_eights`) are solved with its analytic IK.
For another arm, :func:`place_eight` puts the same shape (the same Gerono / Bernoulli curves and
saddle, the same 9 states with the crossing at states 0, 4 and 8) where that arm works: the
crossing at the tool position of the arm's working pose
(:func:`vqtam.robot.plants.arms.nominal_pose`, e.g. the Panda's ``qr``, the UR "home"), or at
``centre``, the tool keeping the orientation of that pose. The joints come from the toolbox's
numerical IK (:func:`vqtam.robot.paths.ik.ik_path`: ``ikine_LM`` from the previous state, every
state
at least 5 deg inside the joint limits, at most 60 deg per joint between consecutive states, FK
back to the point within 1e-6 m). The crossing is solved once and used three times; the lobe
from state 4 starts from the crossing's solution, and the returns to the crossing (3 -> 4,
7 -> 8) are checked for continuity too.

When no ``scale`` is given the eight is tried at 1, 0.75, 0.5 and 0.35 times the benchmark's
size, and the first that fits is kept (``Eight.scale``; the UR3, the smallest arm here, takes
0.5 to 0.75). An eight that fits at no scale raises :class:`vqtam.robot.paths.ik.UnreachableError`
naming the state that failed.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..._validation import check_array, check_choice, check_real
from ..plants.arms import arm_name, nominal_pose, resolve_arm
from .eights import _CROSSING, _N_CYCLE, EIGHT_NAMES, Eight, _shape_parts, get_eight
from .ik import UnreachableError, ik_path

__all__ = ["SCALES", "eight_for", "eight_listing", "place_eight"]

#: Sizes tried, relative to the benchmark's eights, when ``scale`` is not given.
SCALES = (1.0, 0.75, 0.5, 0.35)

_MAX_STEP = np.deg2rad(60.0)


def place_eight(
    robot: Any,
    name: str = "vertical_gerono",
    *,
    centre=None,
    scale: float | None = None,
    q0=None,
    seed: int = 0,
) -> Eight:
    """One of the four eights, placed in the workspace of ``robot``.

    Parameters
    ----------
    robot : str or roboticstoolbox robot
        The arm (:func:`vqtam.robot.plants.arms.resolve_arm`).
    name : str, default="vertical_gerono"
        One of :data:`vqtam.robot.EIGHT_NAMES`.
    centre : array_like, shape (3,), optional
        Where the crossing goes, metres, base frame; default the tool position at the arm's
        working pose.
    scale : float, optional
        Size relative to the benchmark's eight; default the first of :data:`SCALES` that fits.
    q0 : array_like, shape (n_joints,), optional
        The working pose the IK starts from and whose tool orientation (and, without
        ``centre``, tool position) the eight takes, radians; default
        :func:`vqtam.robot.plants.arms.nominal_pose` (for arms whose named poses are stretched out,
        e.g. the KR5's or the LWR4's ``qz``, give a bent one).
    seed : int
        Seed of the IK solver's random restarts.

    Returns
    -------
    Eight
        ``joints`` (9, n_joints), ``points`` (9, 3), ``config="ikine_LM"``, ``robot`` the
        arm's name, ``scale`` the size used.

    Raises
    ------
    UnreachableError
        The eight fits the workspace at no scale (the message names the failing state).
    ValueError
        An unknown eight or robot name, a bad centre or scale.

    Examples
    --------
    >>> from vqtam.robot import place_eight
    >>> e = place_eight("Panda", "vertical_gerono")
    >>> e.joints.shape, e.robot
    ((9, 7), 'Panda')
    """
    check_choice(name, "eight", EIGHT_NAMES)
    model = resolve_arm(robot)
    q_start = nominal_pose(model) if q0 is None else check_array(q0, "q0", ndim=1)
    if q_start.shape != (model.n,):
        raise ValueError(f"q0 must have shape ({model.n},), got an array of shape {q_start.shape}")
    if centre is None:
        c = np.asarray(model.fkine(q_start).t, dtype=float)
    else:
        c = check_array(centre, "centre", ndim=1)
        if c.shape != (3,):
            raise ValueError(f"centre must have shape (3,), metres; got {c.shape}")
    scales = SCALES if scale is None else (check_real(scale, "scale", low=0.0, low_open=True),)
    rotation = np.asarray(model.fkine(q_start).R, dtype=float)
    description, _, offsets = _shape_parts()[name]
    error: UnreachableError | None = None
    for s in scales:
        points = c + s * offsets
        points[_CROSSING[1]] = points[_CROSSING[0]]
        try:
            joints = _solve_cycle(model, points, rotation, q_start, name, seed)
        except UnreachableError as exc:
            error = exc
            continue
        size = "" if s == 1.0 else f", scaled x{s:g}"
        where = f"placed for the {arm_name(model)} at ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}) m"
        closed = np.vstack([joints, joints[:1]])
        pts = np.vstack([points, points[:1]])
        for arr in (closed, pts, rotation):
            arr.flags.writeable = False
        return Eight(
            name,
            f"{description} ({where}{size})",
            closed,
            pts,
            rotation,
            config="ikine_LM",
            robot=arm_name(model),
            scale=float(s),
        )
    tried = ", ".join(f"{s:g}" for s in scales)
    raise UnreachableError(
        f"eight {name!r} does not fit the workspace of the {arm_name(model)} at scale "
        f"{tried}: {error}"
    )


def _solve_cycle(model, points, rotation, q_start, name: str, seed: int) -> np.ndarray:
    """Joints of the 8 states of one period: 0-3 from the start, 5-7 from the crossing."""
    what = f"state of eight {name!r}"
    first = ik_path(model, points[:4], rotation, q0=q_start, what=what, seed=seed)
    second = ik_path(model, points[5:], rotation, q0=first[0], what=what, seed=seed + 5)
    q = np.vstack([first, first[:1], second])
    for a, b in ((3, 4), (7, 0)):
        jump = np.abs(q[b] - q[a])
        if jump.max() > _MAX_STEP:
            j = int(np.argmax(jump))
            raise UnreachableError(
                f"{what} {b} (the crossing) is not reachable continuously from state {a} on "
                f"the {arm_name(model)}: joint {j + 1} would move {np.rad2deg(jump[j]):.1f} deg"
            )
    if _N_CYCLE != len(q):  # pragma: no cover - the benchmark's eights have 8 states
        raise AssertionError(len(q))
    return q


@functools.lru_cache(maxsize=32)
def _placed(robot: str, name: str) -> Eight:
    return place_eight(robot, name)


def eight_for(robot: Any, name: str) -> Eight:
    """The eight ``name`` for the arm ``robot``: the benchmark's own for the PUMA 560
    (:func:`vqtam.robot.get_eight`), otherwise :func:`place_eight` with its defaults (cached
    for arms given by name). This is what the CLI's ``--eight`` uses with ``--robot``."""
    label = arm_name(resolve_arm(robot))
    if label == "Puma560":
        return get_eight(name)
    if isinstance(robot, str):
        return _placed(label, name)
    return place_eight(robot, name)


def eight_listing(robot: Any) -> list[str]:
    """One line per eight for ``robot`` (``vqtam teach --list``): its name, path and joint
    spans (deg on revolute joints, mm on prismatic ones), or why it does not fit the arm."""
    from ..plants.joint_units import prismatic_joints

    model = resolve_arm(robot)
    lines = []
    for name in EIGHT_NAMES:
        try:
            e = eight_for(robot, name)
        except UnreachableError as exc:
            lines.append(f"{name:22s} does not fit this arm: {exc}")
            continue
        spans = e.span_text(prismatic_joints(model, e.joints.shape[1]))
        lines.append(f"{e.name:22s} {e.description} (joint spans {spans})")
    return lines
