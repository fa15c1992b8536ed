r"""Reference sources of the robot loop: what the model commands at each tick.

The loop (:func:`vqtam.robot.loop.closed.run_loop`) is one read -> update -> write cycle at any
rate,
like ros2_control's controllers; a reference source is its "update" and "write": ``next``
gives the reference of the next tick from the measured joints (eq. 12: the measurement is the
newest state of the delay line; eq. 13: the prediction is the setpoint) and ``write`` sends it.
:class:`SetpointSource` is the paper's loop (one setpoint per step, the plant settles);
:class:`ControlRate` is the base of the control-rate sources
(:mod:`vqtam.robot.loop.dense_per_step`,
:mod:`vqtam.robot.loop.dense_via_points`).

A :class:`vqtam.TrajectoryModel` is stepped through its compiled fast path (one kernel call per
step, the novelty from the same winner search); other models through ``predict_next`` and, if
they have it, ``novelty``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..plants.plant import Plant

__all__ = ["ControlRate", "SetpointSource", "measure_novelty"]


class _FastStepper:
    """A vqtam ``FastPredictor``: the delay line and the winner search in one compiled call.

    The novelty is the fast path's own ``distance``: the masked distance of x_in to its winner
    (eq. 6), from the same search that gives the setpoint; it equals ``model.novelty``
    (tested).
    """

    def __init__(self, fast: Any, history: np.ndarray, need_novelty: bool) -> None:
        fast.reset(history)
        self.fast = fast
        self.need_novelty = need_novelty

    def _novelty(self):
        if not self.need_novelty:
            return None
        if self.need_novelty is True:
            return self.fast.distance
        return self.need_novelty.of_fast(self.fast)  # (rad, m): an arm with both kinds

    def first(self) -> tuple[np.ndarray, float | None]:
        y = self.fast.predict(self.fast.x_in.copy())
        return np.array(y), self._novelty()

    def next(self, measured: np.ndarray) -> tuple[np.ndarray, float | None]:
        y = self.fast.step(measured)
        return np.array(y), self._novelty()


class _GenericStepper:
    """Any model with ``predict_next(history)`` (and optionally ``novelty(history)``)."""

    def __init__(self, model: Any, history: np.ndarray, need_novelty: bool) -> None:
        self.model = model
        self.h = history.copy()
        self.need_novelty = need_novelty if callable(getattr(model, "novelty", None)) else False

    def _out(self) -> tuple[np.ndarray, float | None]:
        sp = np.array(self.model.predict_next(self.h), dtype=float).ravel()
        return sp, measure_novelty(self.model, self.h, self.need_novelty)

    def first(self) -> tuple[np.ndarray, float | None]:
        return self._out()

    def next(self, measured: np.ndarray) -> tuple[np.ndarray, float | None]:
        self.h[:-1] = self.h[1:]
        self.h[-1] = measured
        return self._out()


def measure_novelty(model: Any, history: np.ndarray, request: Any):
    """The novelty of ``history`` as the supervisor asked for it (``novelty_request``):
    None (not asked), the model's distance, or (rad, m) per joint kind (a NoveltySplit)."""
    if not request:
        return None
    if request is True:
        return float(model.novelty(history))
    return request.of_history(history)


def _stepper(model: Any, history: np.ndarray, need_novelty: bool):
    from ...fastpath import FastPredictor

    fast_path = getattr(model, "fast_path", None)
    if callable(fast_path):
        try:
            fast = fast_path()
        except (ValueError, TypeError, NotImplementedError):
            fast = None  # a model that cannot serve one: it predicts through predict_next
        if (
            isinstance(fast, FastPredictor)
            and getattr(fast, "n_line", fast.n_delay) == history.size
        ):
            return _FastStepper(fast, history, need_novelty)
    return _GenericStepper(model, history, need_novelty)


class SetpointSource:
    """The reference of :func:`reproduce`: one setpoint per step from the model, commanded.

    A reference source is what varies between the loop's rates (ros2_control's "update"):
    ``next(measured_q, measured_qd)`` gives the reference of the next tick,
    ``(setpoint, qd_ref, qdd_ref, novelty)``, from the measured joints; ``write`` sends it
    to the plant. Here the plant plans and settles each move itself (``plant.command``);
    :mod:`vqtam.robot.loop.dense` has the control-rate sources (``plant.track``).
    """

    unit = "step"

    def __init__(self, model: Any, history: np.ndarray, need_novelty: bool) -> None:
        self.stepper = _stepper(model, history, need_novelty)
        self.started = False

    def next(self, measured: np.ndarray, measured_qd=None):
        if self.started:
            sp, nov = self.stepper.next(measured)
        else:
            sp, nov = self.stepper.first()
            self.started = True
        return sp, None, None, nov

    @staticmethod
    def write(plant: Plant, setpoint: np.ndarray, qd_ref, qdd_ref) -> None:
        plant.command(setpoint)


class ControlRate:
    """A reference source of the one loop (:func:`vqtam.robot.loop.cycle.run_loop`) at 1 kHz.

    Writes each reference sample through ``plant.track`` (one sample per control tick).
    """

    unit = "tick"

    @staticmethod
    def write(plant: Plant, setpoint, qd_ref, qdd_ref) -> None:
        plant.track(setpoint, qd_ref, qdd_ref)
