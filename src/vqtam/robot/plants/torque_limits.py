"""The motor torque limits of a simulated arm: cited, read from its model, given, or refused.

A dynamic plant without torque limits can do what no motor can (the dense eights ask the PUMA
for up to 1528 deg/s), so every dynamic plant runs with limits, and they come from one of:

- the PUMA 560: the published maxima :data:`vqtam.robot.plants.mujoco.model.PUMA_TORQUE_LIMITS`
  (Armstrong, Khatib and Burdick 1986);
- the model: a URDF's ``<limit effort="...">`` (the toolbox's links carry it as ``tlim``), an
  MJCF's actuator ``forcerange`` times its ``gear``
  (:func:`vqtam.robot.plants.mujoco.file_limits.file_torque_limits`); the toolbox's DH Panda
  takes its URDF twin's (:data:`PANDA_TORQUE_LIMITS`);
- the user: ``torque_limits=[...]`` (N m per joint, or one for all), or ``torque_limits=None``,
  an explicit "no limits" that the log's meta records.

Limits a model gives are refused when they are placeholders (:func:`placeholder_reason`): a
value that is zero, negative or not finite (rtb-data's LBR iiwa, IRB140 and KR16 URDFs say
``effort="0"``), or the same value on every joint (a real arm's wrist motors are weaker than its
shoulder's; the toolbox's URDF Panda is 87 / 12 N m). An arm left with none is refused in one
line that names it and says how to pass them (:class:`TorqueLimitsMissing`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arms import ArmUnavailableError

__all__ = [
    "PANDA_TORQUE_LIMITS",
    "TorqueLimitsMissing",
    "checked_model_limits",
    "model_torque_limits",
    "placeholder_reason",
    "resolve_torque_limits",
]

#: Franka Emika Panda joint torque limits, N m, joints 1-7: the ``effort`` of rtb-data's
#: ``franka_description`` URDF (the toolbox's URDF Panda's ``tlim``; Franka's datasheet
#: values), given to the toolbox's DH Panda, which carries none (a test holds them equal).
PANDA_TORQUE_LIMITS = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)

_HOW = (
    "pass torque_limits=[T1, ..., Tn] in N m (CLI: --torque-limits T1,...,Tn), or "
    "torque_limits=None (CLI: --torque-limits none) to run without limits"
)


class TorqueLimitsMissing(ArmUnavailableError):
    """A dynamic plant's arm has no usable torque limits in its model, and none were given."""


def placeholder_reason(limits) -> str | None:
    """Why model-given torque limits look like a placeholder, or None if they look real.

    Parameters
    ----------
    limits : array_like, shape (n_joints,)
        N m.

    Returns
    -------
    str or None
        ``"a value is 0, negative or not finite"``, ``"every joint has the same N N m"`` (more
        than one joint), or None.
    """
    lim = np.asarray(limits, dtype=float).ravel()
    if lim.size == 0 or not np.all(np.isfinite(lim)) or np.any(lim <= 0):
        return "a value is 0, negative or not finite"
    if lim.size > 1 and np.all(lim == lim[0]):
        return f"every joint has the same {lim[0]:g} N m"
    return None


def model_torque_limits(model: Any, name: str) -> tuple[np.ndarray | None, str]:
    """The torque limits an arm's model gives, N m (n_joints,), and where they come from.

    Parameters
    ----------
    model : roboticstoolbox robot
    name : str
        Its canonical name (:func:`vqtam.robot.plants.arms.arm_name`).

    Returns
    -------
    limits : ndarray, shape (n_joints,), or None
        None when the model has none (the source then says so).
    source : str
        E.g. ``"published maxima (Armstrong, Khatib and Burdick 1986)"``, ``"the URDF's
        effort"``, ``"none in the model"``.
    """
    if name == "Puma560":
        from .mujoco.model import PUMA_TORQUE_LIMITS

        return np.array(PUMA_TORQUE_LIMITS, dtype=float), (
            "published maxima (Armstrong, Khatib and Burdick 1986)"
        )
    if name == "Panda" and hasattr(model, "mdh"):  # the DH model: its URDF twin's
        return np.array(PANDA_TORQUE_LIMITS, dtype=float), "the toolbox's URDF Panda's effort"
    links = [link for link in getattr(model, "links", ()) if getattr(link, "isjoint", True)]
    tl = [getattr(link, "tlim", None) for link in links]
    if links and all(t is not None for t in tl):
        lim = np.array([float(np.max(np.abs(np.ravel(t)))) for t in tl])
        return lim, "the URDF's effort"
    return None, "none in the model"


def checked_model_limits(lim, source: str, name: str) -> np.ndarray:
    """Model-given limits ``lim`` (from ``source``), or :class:`TorqueLimitsMissing` (one
    line naming the arm ``name``, why, and how to pass them) when None or a placeholder."""
    why = source if lim is None else placeholder_reason(lim)
    if lim is None or why is not None:
        shown = "" if lim is None else f" ({source}: {', '.join(f'{t:g}' for t in lim)})"
        raise TorqueLimitsMissing(
            f"robot {name!r} has no usable torque limits{shown}: {why}; {_HOW}"
        )
    return np.asarray(lim, dtype=float)


def resolve_torque_limits(spec: Any, model: Any, name: str, n: int) -> np.ndarray | None:
    """The torque limits in force, N m (n,), or None (unlimited, asked for explicitly).

    Parameters
    ----------
    spec : "auto", array_like of shape (n,) or scalar, or None
        ``"auto"``: the model's (:func:`model_torque_limits`), refused when missing or a
        placeholder (:func:`placeholder_reason`); n positive torques (or one for all); None:
        no limits.
    model : roboticstoolbox robot or None
    name : str
        The arm's name, for the messages.
    n : int
        Number of joints.

    Raises
    ------
    TorqueLimitsMissing
        ``"auto"`` for an arm whose model has no real limits (one line: the arm, why, how).
    ValueError
        Given limits that are not n positive finite torques.
    """
    if spec is None:
        return None
    if isinstance(spec, str):
        if spec != "auto":
            raise ValueError(
                f"torque_limits must be 'auto', {n} torques (N m) or None, got {spec!r}"
            )
        return checked_model_limits(*model_torque_limits(model, name), name)
    try:
        lim = np.broadcast_to(np.asarray(spec, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ValueError(
            f"torque_limits must be {n} positive torques (N m), got {spec!r}"
        ) from None
    if not np.all(np.isfinite(lim)) or np.any(lim <= 0):
        raise ValueError(f"torque_limits must be {n} positive torques (N m), got {spec!r}")
    return lim
