"""The torque limits an arm file gives: a URDF's joint ``effort``, an MJCF's actuator ranges.

:func:`file_torque_limits` reads them per joint, in the compiled model's joint order:

- URDF: ``<joint name="..."><limit effort="E"/></joint>`` gives E N m (N for a prismatic joint);
  MuJoCo's URDF import drops it, so it is read from the XML;
- MJCF: the joint's actuator ``forcerange`` (when ``forcelimited``) times its ``gear``, else a
  ``motor``'s ``ctrlrange`` times its gain and gear (MuJoCo: joint torque = gear x actuator
  force, force = gain x ctrl, clamped to forcerange).

A joint with none gives None for the whole arm; the plant then refuses the run unless limits
are given (:func:`vqtam.robot.plants.torque_limits.resolve_torque_limits` says how).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["file_torque_limits"]

_MOVING = ("revolute", "continuous", "prismatic")


def _urdf_efforts(path: Path) -> dict[str, float]:
    """Joint name -> |effort| of a URDF's moving joints that state one."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return {}
    out = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") in _MOVING and limit is not None and limit.get("effort"):
            try:
                out[str(joint.get("name"))] = abs(float(limit.get("effort")))
            except ValueError:
                continue
    return out


def _mjcf_limit(model: Any, j: int) -> float | None:
    """|joint torque| limit of joint j from its actuator in a compiled model, or None."""
    import mujoco

    for a in range(model.nu):
        if (
            model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT
            or model.actuator_trnid[a, 0] != j
        ):
            continue
        gear = abs(float(model.actuator_gear[a, 0]))
        if model.actuator_forcelimited[a]:
            return gear * float(np.max(np.abs(model.actuator_forcerange[a])))
        motor = (
            model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
            and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
        )
        if motor and model.actuator_ctrllimited[a]:
            gain = abs(float(model.actuator_gainprm[a, 0]))
            return gear * gain * float(np.max(np.abs(model.actuator_ctrlrange[a])))
        return None
    return None


def file_torque_limits(path, model: Any, joint_names) -> tuple[np.ndarray | None, str]:
    """The torque limits the arm file gives, per joint, and where they come from.

    Parameters
    ----------
    path : path-like
        The URDF or MJCF file.
    model : mujoco.MjModel
        The file's compiled model (its joints in ``joint_names``' order).
    joint_names : sequence of str
        The model's joints, first ``len(joint_names)`` of ``model.jnt_*``.

    Returns
    -------
    limits : ndarray, shape (n_joints,), or None
        N m (N for prismatic joints); None when a joint has none (``source`` names it).
    source : str
        ``"the URDF's effort"``, ``"the MJCF's actuator ranges"`` or why there are none.
    """
    path = Path(path)
    if path.suffix.lower() == ".urdf":
        efforts = _urdf_efforts(path)
        missing = [n for n in joint_names if n not in efforts]
        if missing:
            return None, f"joint {missing[0]!r} has no <limit effort=...> in the URDF"
        return np.array([efforts[n] for n in joint_names]), "the URDF's effort"
    lims = [_mjcf_limit(model, j) for j in range(len(joint_names))]
    for name, lim in zip(joint_names, lims, strict=True):
        if lim is None:
            return None, (
                f"joint {name!r}'s actuator has no forcerange (forcelimited) or motor ctrlrange"
            )
    return np.array(lims, dtype=float), "the MJCF's actuator ranges"
