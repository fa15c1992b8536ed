"""The supervisor's thresholds for one run, resolved from the plant and the model.

:class:`~vqtam.robot.Supervisor` takes its bounds as numbers, ``None`` (rule off) or
``"auto"``; :meth:`~vqtam.robot.Supervisor.reset` turns each into the value in force for the
run with the functions here: the velocity bound from the training data, the novelty threshold
from the training quantisation error (eq. 6 metric), and the echo rule from whether the plant's
``read`` is a simulator's. The speed limits are :func:`vqtam.robot.safety.rules.resolve_speed`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..plants.joint_units import per_joint

__all__ = [
    "ECHO_READINGS_AUTO",
    "check_positive",
    "check_qlim",
    "novelty_off_reason",
    "novelty_unit",
    "resolve_echo",
    "resolve_novelty",
    "resolve_step",
]

#: Consecutive exact echoes of the setpoint that stop a run with ``echo_readings="auto"``.
ECHO_READINGS_AUTO = 3


def check_positive(value: Any, name: str) -> np.ndarray:
    """``value`` as an array of positive finite numbers (a scalar or one per joint)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be a positive number or one per joint, got {value!r}")
    return arr


def check_qlim(qlim: Any, n_joints: int, owner: str = "plant.qlim") -> np.ndarray:
    """The joint limits of a plant as a (2, n_joints) float array, radians, or a ValueError.

    Every limit must be a finite number and each lower limit below its upper one: a NaN
    (which compares False with everything) would otherwise switch the joint-limit rule off
    for its joint without a word, and an infinite one leaves nothing to keep a margin from.
    """
    try:
        arr = np.array(qlim, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{owner} must be numbers, shape (2, {n_joints}), got {qlim!r} ({exc})"
        ) from None
    if arr.shape != (2, n_joints):
        raise ValueError(
            f"{owner} must have shape (2, {n_joints}) (lower, upper limit per joint, rad), got "
            f"an array of shape {arr.shape}"
        )
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        row, j = bad[0]
        side = ("lower", "upper")[row]
        raise ValueError(
            f"{owner}: joint {j + 1}'s {side} limit is {arr[row, j]}, expected a finite angle "
            "(rad); a non-finite limit would switch the joint-limit rule off"
        )
    inverted = np.flatnonzero(arr[0] >= arr[1])
    if inverted.size:
        j = inverted[0]
        raise ValueError(
            f"{owner}: joint {j + 1}'s limits [{np.rad2deg(arr[0, j]):.2f}, "
            f"{np.rad2deg(arr[1, j]):.2f}] deg are empty, expected lower < upper"
        )
    return arr


def resolve_step(
    spec: Any, model: Any, n_joints: int, factor: float, margin: float
) -> np.ndarray | None:
    """The velocity bound in force, radians per step (n_joints,), or None (rule off).

    ``spec``: None, a number or one per joint, or ``"auto"``: ``factor`` x the largest joint
    step between consecutive training states (``model.training_sequences_``, closed when the
    model is cyclic) + ``margin``; None when the model exposes no training data.
    """
    if spec is None:
        return None
    if not isinstance(spec, str):
        return np.broadcast_to(check_positive(spec, "max_joint_step"), (n_joints,)).copy()
    seqs = getattr(model, "training_sequences_", None)
    if not seqs:
        return None
    steps = []
    for s in seqs:
        s = np.asarray(s, dtype=float)
        closed = np.vstack([s, s[:1]]) if getattr(model, "cyclic_", False) else s
        if len(closed) > 1:
            steps.append(np.abs(np.diff(closed, axis=0)).max(axis=0))
    if not steps:
        return None
    return factor * np.max(steps, axis=0) + margin


def resolve_novelty(
    spec: Any, model: Any, factor: float, margin: float, prismatic: Any = None
) -> float | np.ndarray | None:
    """The novelty threshold in force (units of the states), or None (rule off).

    ``"auto"``: ``factor`` x the training quantisation error (the mean distance of the training
    inputs to their winners, eq. 6 metric) + ``margin``; None for a model without one.

    Units (``prismatic``, one bool per joint, :mod:`vqtam.robot.plants.joint_units`): on a
    revolute arm the novelty is one distance in radians (``margin`` too); on an all-prismatic
    arm in metres, and ``margin`` (an angle) counts as the same number of millimetres
    (:func:`~vqtam.robot.plants.joint_units.per_joint`). On an arm with both kinds one
    distance would sum radians and metres, which vqtam never does: the residual to the winner
    is judged per kind (:mod:`vqtam.robot.safety.novelty_kinds`) and the threshold is a pair
    (revolute rad, prismatic m), ndarray shape (2,): ``"auto"`` gives each kind its own
    quantisation error x ``factor`` + ``margin`` (x rad, x mm); a pair is taken as given; a
    single number is refused (ValueError naming what to pass). ``"auto"`` on a model with no
    input vector to split leaves the rule off, with the reason :func:`novelty_off_reason`
    gives (recorded in the log's meta).
    """
    if spec is None:
        return None
    kinds = _novelty_kinds(prismatic)
    if kinds == "mixed":
        return _resolve_mixed(spec, model, factor, margin, prismatic)
    if not isinstance(spec, str):
        return float(spec)
    qe = getattr(getattr(model, "estimator_", None), "quantization_error_", None)
    if qe is None or not callable(getattr(model, "novelty", None)):
        return None
    if kinds == "m":
        margin = float(per_joint(margin, [True])[0])  # x deg -> x mm
    return factor * float(qe) + margin


def _resolve_mixed(spec, model, factor, margin, prismatic) -> np.ndarray | None:
    from .novelty_kinds import split_for

    if not isinstance(spec, str):
        pair = np.asarray(spec, dtype=float)
        if pair.shape != (2,) or not np.all(np.isfinite(pair)) or np.any(pair <= 0):
            raise ValueError(
                f"novelty_threshold on this arm must be 'auto', None or a pair (revolute rad, "
                f"prismatic m) of positive numbers, got {spec!r}: " + _mixed_reason(prismatic)
            )
        if split_for(model, prismatic) is None:
            raise ValueError(
                "novelty_threshold: the model has no input vector to split by joint kind (a "
                f"fitted vqtam.TrajectoryModel), got {type(model).__name__}; pass None"
            )
        return pair
    split = split_for(model, prismatic)
    return None if split is None else split.auto(factor, margin)


def novelty_unit(prismatic: Any = None) -> str:
    """The unit of the novelty distance on an arm: ``"rad"``, ``"m"`` or ``"mixed"``."""
    return _novelty_kinds(prismatic)


def novelty_off_reason(spec: Any, prismatic: Any = None, model: Any = None) -> str | None:
    """Why ``novelty_threshold=spec`` leaves the rule off on this arm (None: it does not)."""
    from .novelty_kinds import split_for

    if (
        isinstance(spec, str)
        and _novelty_kinds(prismatic) == "mixed"
        and split_for(model, prismatic) is None
    ):
        return (
            "off: " + _mixed_reason(prismatic) + f"; the model ({type(model).__name__}) has "
            "no input vector to split by kind"
        )
    return None


def _novelty_kinds(prismatic: Any) -> str:
    pris = np.zeros(0, dtype=bool) if prismatic is None else np.asarray(prismatic, dtype=bool)
    if pris.size == 0 or not pris.any():
        return "rad"
    return "m" if pris.all() else "mixed"


def _mixed_reason(prismatic: Any) -> str:
    joints = ", ".join(str(j + 1) for j in np.flatnonzero(np.asarray(prismatic, dtype=bool)))
    return (
        f"prismatic joint(s) {joints} (m) beside revolute ones (rad): one novelty distance "
        "would sum radians and metres (vqtam judges the two kinds apart, deg and mm, never "
        "summed)"
    )


def resolve_echo(spec: Any, plant: Any) -> int | None:
    """Exact echoes of the setpoint that stop the run, or None (rule off).

    ``"auto"``: :data:`ECHO_READINGS_AUTO` for a driver; off for vqtam's simulators and for a
    plant that declares ``exact_readings = True`` (an ideal arm that reaches its setpoints
    exactly by design, e.g. :class:`~vqtam.robot.KinematicArm` with ``tracking_std_deg=0``,
    or a driver wrapping one).
    """
    if spec is None or not isinstance(spec, str):
        return spec
    from ..loop.watchdog import is_simulator

    if is_simulator(plant, "read") or getattr(plant, "exact_readings", False) is True:
        return None
    return ECHO_READINGS_AUTO
