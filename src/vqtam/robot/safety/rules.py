"""Stop reasons and the measurement rules of the supervisor that need no state of their own.

:data:`STOP_REASONS` names every way a reproduction ends; :func:`parse_reading` decides whether
what a driver's ``read`` returned is a measurement at all (a malformed reading is a stop, never
an exception); :func:`resolve_speed` and :func:`speed_stop` are the joint speed rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._validation import describe
from ..plants.joint_units import format_joint
from ..plants.plant import Measurement

__all__ = ["STOP_REASONS", "Stop", "parse_reading", "resolve_speed", "speed_stop"]

#: Why a reproduction ended: reason -> meaning.
STOP_REASONS = {
    "completed": "all requested steps were reproduced",
    "feedback_timeout": "no measurement arrived within the timeout",
    "command_timeout": "a command to the plant did not return within the command timeout",
    "stale_measurement": "the measurement's timestamp was not newer than the previous one",
    "invalid_measurement": "the measurement had NaN/inf or the wrong number of joints",
    "invalid_setpoint": "the model produced NaN/inf or the wrong number of joints",
    "joint_limit": "a setpoint or a measurement was outside the joint limits (with margin)",
    "collision": "a link or the tool was too close to a declared obstacle",
    "velocity": "the step from the previous setpoint exceeded the velocity bound",
    "speed": "a commanded or measured joint speed exceeded the arm's joint speed limits",
    "frozen_measurement": "the arm was commanded to move but the measurement did not change",
    "tracking": "the arm was farther from its setpoint than the tracking bound",
    "novelty": "the measured state was far from anything learned",
    "following_error": "the plant's servo could not bring the arm to the setpoint (a drive trip)",
    "plant_error": "the plant raised an error",
    "model_error": "the model raised an error",
    "supervisor_error": "a supervisor rule or the loop itself raised an error (a bug)",
    "interrupted": "the run was interrupted (KeyboardInterrupt)",
}


@dataclass(frozen=True)
class Stop:
    """Why the loop stopped: a key of :data:`STOP_REASONS` and a message for people."""

    reason: str
    message: str

    @classmethod
    def from_plant_error(cls, exc: BaseException, where: str) -> Stop:
        """The stop for an exception of the plant: its ``stop_reason`` when it names one of
        :data:`STOP_REASONS` (a plant that stops the arm itself, e.g. the MuJoCo plant's
        per-step collision check), else ``plant_error``."""
        reason = getattr(exc, "stop_reason", None)
        if reason in STOP_REASONS:
            return cls(reason, f"{where}: {exc}")
        return cls("plant_error", f"{where}: {type(exc).__name__}: {exc}")


def _deg(x: float, prismatic: Any = False) -> str:
    """A joint value for a message: rad in deg, or (``prismatic``) m in mm."""
    return format_joint(x, bool(prismatic))


def parse_reading(m: Any, n_joints: int) -> tuple[np.ndarray | None, str | None]:
    """The joints of a reading ``(q, None)``, or ``(None, why)`` it is not a valid measurement.

    A valid reading is a :class:`~vqtam.robot.Measurement` (or an object with ``q`` and
    ``timestamp``) whose ``q`` (and ``qd``, when given) are ``n_joints`` finite real numbers:
    not a string, dict, bool, complex or object array, of shape (n_joints,).
    """
    if not isinstance(m, Measurement) and not (hasattr(m, "q") and hasattr(m, "timestamp")):
        return None, (f"the plant returned {describe(m)} instead of a Measurement(q, timestamp)")
    for name in ("q", "qd", "qd_peak", "error_peak"):
        raw = getattr(m, name, None)
        if raw is None and name != "q":
            continue
        what = f"measurement {name}"
        if isinstance(raw, (str, bytes, dict)) or raw is None:
            return None, f"{what} is {describe(raw)}, not {n_joints} joint values"
        try:
            arr = np.asarray(raw)
            if arr.dtype.kind not in "iuf":
                raise TypeError(f"dtype {arr.dtype}")
            arr = arr.astype(float)
        except (TypeError, ValueError) as exc:
            return None, f"{what} is {describe(raw)}, not numbers ({exc})"
        if arr.shape != (n_joints,) or not np.isfinite(arr).all():
            return None, (
                f"the plant measured {name} = {np.array2string(arr, precision=4)} instead "
                f"of {n_joints} finite joint values"
            )
        if name == "q":
            q = arr
    return q, None


def resolve_speed(spec: Any, plant: Any, n_joints: int) -> np.ndarray | None:
    """Joint speed limits in force, rad/s (n_joints,), or None (rule off).

    ``spec``: None, a number or one per joint (checked by the supervisor), or ``"auto"``: the
    plant's ``qd_max``, else its toolbox model's ``qdlim``, when finite and positive.
    """
    if spec is None:
        return None
    if not isinstance(spec, str):
        return np.broadcast_to(np.asarray(spec, dtype=float), (n_joints,)).copy()
    for source in (
        lambda: getattr(plant, "qd_max", None),
        lambda: getattr(plant.robot, "qdlim", None),
    ):
        try:
            v = source()
        except Exception:
            v = None
        if v is None:
            continue
        v = np.asarray(v, dtype=float).ravel()
        if v.shape == (n_joints,) and np.all(np.isfinite(v)) and np.all(v > 0):
            return v.copy()
    return None


def speed_stop(speed: np.ndarray, limit: np.ndarray, what: str, prismatic=None) -> Stop | None:
    """The speed rule: ``speed`` (n_joints,) rad/s (m/s on ``prismatic`` joints) of a ``what``
    ("setpoint", "measured", "plan": the peak of the motion a plant plans to a setpoint)."""
    over = np.flatnonzero(speed > limit)
    if not over.size:
        return None
    j = over[0]
    p = False if prismatic is None else bool(np.asarray(prismatic)[j])
    if what == "plan":
        return Stop(
            "speed",
            f"the motion to the setpoint would move joint {j + 1} at up to {_deg(speed[j], p)}/s, "
            f"above its speed limit {_deg(limit[j], p)}/s (a setpoint stream faster than the arm "
            "can follow; speed_policy='scale' / --speed-policy scale stretches it in time)",
        )
    why = (
        "a setpoint stream faster than the arm can follow"
        if what == "setpoint"
        else "the arm moves faster than it can"
    )
    return Stop(
        "speed",
        f"{what} joint {j + 1} moves at {_deg(speed[j], p)}/s, above its speed limit "
        f"{_deg(limit[j], p)}/s ({why})",
    )
