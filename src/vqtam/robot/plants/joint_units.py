r"""Joint units: revolute joints in radians, prismatic joints in metres; deg and mm for people.

Inside vqtam a joint value is in the joint's SI unit: radians for a revolute joint, metres for
a prismatic one (the Stanford arm's joint 3, a URDF ``prismatic`` joint, an MJCF ``slide``).
Where a person reads it (messages, the CLI summary, ``vqtam plot``, CLI thresholds) a revolute
joint is shown in degrees and a prismatic one in millimetres:

.. math:: \text{display}_j = \begin{cases} x_j \cdot 180/\pi & \text{revolute (deg)} \\
          x_j \cdot 1000 & \text{prismatic (mm)} \end{cases}

One rule ties the two kinds where a threshold is given as one number for every joint (the
supervisor's ``limit_margin``, ``max_joint_step``, ...; the CLI's ``--...-deg`` options): the
number is the revolute joints' angle, and a prismatic joint gets **the same number in
millimetres** (2 deg of margin on a revolute joint, 2 mm on a prismatic one;
:func:`per_joint`). Per-joint arrays are taken as they are, in each joint's own unit.

Summary metrics of a mixed arm (an NRMSE over the joints) are never a sum of degrees and
millimetres: :func:`per_kind` splits them by unit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "DEG",
    "MM",
    "format_joint",
    "format_spans",
    "from_display",
    "per_joint",
    "per_kind",
    "prismatic_joints",
    "to_display",
    "unit_labels",
]

DEG = "deg"
MM = "mm"
_DEG_PER_RAD = 180.0 / np.pi
_MM_PER_M = 1000.0


def prismatic_joints(arm: Any, n_joints: int | None = None) -> np.ndarray:
    """Which joints of an arm are prismatic, a bool array (n_joints,).

    Parameters
    ----------
    arm : plant, roboticstoolbox robot, mujoco.MjModel or None
        A plant with ``prismatic`` (or ``robot``), a toolbox model (its joint links'
        ``isprismatic``), or a MuJoCo model (``jnt_type`` slide). None: all revolute.
    n_joints : int, optional
        Number of joints (default the arm's).
    """
    mask = getattr(arm, "prismatic", None)
    if mask is None and hasattr(arm, "jnt_type"):  # a MuJoCo model
        import mujoco

        mask = np.asarray(arm.jnt_type) == int(mujoco.mjtJoint.mjJNT_SLIDE)
    if mask is None:
        model = arm if hasattr(arm, "links") else getattr(arm, "robot", None)
        links = [ln for ln in getattr(model, "links", ()) if getattr(ln, "isjoint", True)]
        mask = [bool(getattr(ln, "isprismatic", False)) for ln in links] if links else None
    if mask is None:
        n = 0 if n_joints is None else n_joints
        return np.zeros(n, dtype=bool)
    mask = np.asarray(mask, dtype=bool).ravel()
    if n_joints is not None:
        mask = mask[:n_joints] if mask.size >= n_joints else np.zeros(n_joints, dtype=bool)
    return mask


def _scale(prismatic) -> np.ndarray:
    return np.where(np.asarray(prismatic, dtype=bool), _MM_PER_M, _DEG_PER_RAD)


def to_display(values, prismatic) -> np.ndarray:
    """Joint values (..., n_joints), rad / m, in deg / mm (revolute / prismatic)."""
    return np.asarray(values, dtype=float) * _scale(prismatic)


def from_display(values, prismatic) -> np.ndarray:
    """Joint values (..., n_joints), deg / mm, in rad / m: the inverse of :func:`to_display`."""
    return np.asarray(values, dtype=float) / _scale(prismatic)


def unit_labels(prismatic) -> list[str]:
    """The display unit of each joint: ``"deg"`` or ``"mm"``."""
    return [MM if p else DEG for p in np.asarray(prismatic, dtype=bool).ravel()]


def format_joint(value: float, prismatic: bool = False, digits: int = 2) -> str:
    """One joint value (rad or m) for people: ``"12.30 deg"`` or ``"45.00 mm"``."""
    if prismatic:
        return f"{value * _MM_PER_M:.{digits}f} {MM}"
    return f"{value * _DEG_PER_RAD:.{digits}f} {DEG}"


def format_spans(values, prismatic=None, digits: int = 0) -> str:
    """One value per joint (rad / m) for people: ``"12, 30, 8 deg"`` on a revolute arm, each
    with its unit where a joint is prismatic (``"12 deg, 30 deg, 80 mm"``)."""
    values = np.asarray(values, dtype=float).ravel()
    prismatic = np.zeros(values.size, dtype=bool) if prismatic is None else prismatic
    shown = to_display(values, prismatic)
    if not np.any(prismatic):
        return f"{', '.join(f'{v:.{digits}f}' for v in shown)} {DEG}"
    units = unit_labels(prismatic)
    return ", ".join(f"{v:.{digits}f} {u}" for v, u in zip(shown, units, strict=True))


def per_joint(value, prismatic) -> np.ndarray:
    """A threshold for every joint, rad / m (n_joints,).

    A scalar is the revolute joints' angle, radians; a prismatic joint gets the same number in
    millimetres (``value`` x 180/pi mm, i.e. 1 deg <-> 1 mm). An array of one value per joint
    is taken as it is (each joint in its own unit).
    """
    prismatic = np.asarray(prismatic, dtype=bool).ravel()
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.where(prismatic, float(arr) * _DEG_PER_RAD / _MM_PER_M, float(arr))
    return np.broadcast_to(arr, prismatic.shape).astype(float)


def per_kind(values, prismatic) -> dict[str, np.ndarray]:
    """Joint columns (..., n_joints), rad / m, split by display unit: ``{"deg": ..., "mm":
    ...}`` in deg / mm, only the kinds the arm has (a revolute-only arm gives ``"deg"``)."""
    arr = np.asarray(values, dtype=float)
    prismatic = np.asarray(prismatic, dtype=bool).ravel()
    out = {}
    if np.any(~prismatic):
        out[DEG] = arr[..., ~prismatic] * _DEG_PER_RAD
    if np.any(prismatic):
        out[MM] = arr[..., prismatic] * _MM_PER_M
    return out
