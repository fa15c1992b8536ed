"""``mode="per_step"`` of :func:`vqtam.robot.reproduce_dense`: the model predicts every tick.

The reference of every control tick is the model's prediction theta_hat(t + dt) (eq. 13) from
the last ``memory`` measured ticks, with a feedforward velocity and acceleration
(:data:`FEEDFORWARDS`; the reasons are in the docstring of :mod:`vqtam.robot.loop.dense`).
"""

from __future__ import annotations

import numpy as np

from .reference import ControlRate, SetpointSource

__all__ = ["FEEDFORWARDS", "PerStep"]


def _ff_implied(sp, q, sp_prev, qd_prev, dt):
    qd = (sp - q) / dt
    return qd, (qd - qd_prev) / dt


def _ff_difference(sp, q, sp_prev, qd_prev, dt):
    qd = (sp - sp_prev) / dt
    return qd, (qd - qd_prev) / dt


def _ff_none(sp, q, sp_prev, qd_prev, dt):
    return np.zeros_like(sp), np.zeros_like(sp)


#: Feedforward of ``mode="per_step"``: name -> f(prediction, measured, previous prediction,
#: previous reference velocity, dt) -> (qd_r, qdd_r).
FEEDFORWARDS = {
    "implied": _ff_implied,
    "difference": _ff_difference,
    "none": _ff_none,
}


class PerStep(ControlRate, SetpointSource):
    """Reference of every tick from the model: the sparse source's setpoint + feedforward."""

    def __init__(self, model, history, need_novelty, feedforward, dt, qd0) -> None:
        super().__init__(model, history, need_novelty)
        self.ff = FEEDFORWARDS[feedforward]
        self.dt = dt
        self.sp_prev = history[-1].copy()
        self.qd_prev = qd0.copy()

    def next(self, measured: np.ndarray, measured_qd=None):
        sp, _, _, nov = super().next(measured)
        if sp.shape != self.sp_prev.shape or not np.all(np.isfinite(sp)):
            return sp, None, None, nov  # the supervisor rejects it
        qd, qdd = self.ff(sp, measured, self.sp_prev, self.qd_prev, self.dt)
        self.sp_prev, self.qd_prev = sp, qd
        return sp, qd, qdd, nov
