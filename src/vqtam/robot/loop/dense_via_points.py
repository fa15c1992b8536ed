"""``mode="via_points"`` of :func:`vqtam.robot.reproduce_dense`: via points, jtraj between.

The model predicts a via point every ``via_period`` seconds (and one more, fed back, for the
velocity there); the toolbox's ``jtraj`` (a quintic, in the fixed order of
:func:`vqtam.robot.paths.quintic.jtraj`) joins the segment's start to it at the
control rate (:data:`INTERPOLATIONS`, :data:`SEGMENT_STARTS`; the reasons are in the docstring
of :mod:`vqtam.robot.loop.dense`).
"""

from __future__ import annotations

import numpy as np

from ..paths.quintic import jtraj
from .reference import ControlRate, measure_novelty

__all__ = ["INTERPOLATIONS", "SEGMENT_STARTS", "ViaPoints"]


def _segment_jtraj(q0, qd0, p1, p2, n, dt, rest=False):
    t = np.arange(n + 1) * dt
    if rest:
        tr = jtraj(q0, p1, t)
    else:
        v1 = (p2 - q0) / (2.0 * n * dt)
        tr = jtraj(q0, p1, t, qd0=qd0, qd1=v1)
    return tr.q[1:], tr.qd[1:], tr.qdd[1:]


def _segment_jtraj_rest(q0, qd0, p1, p2, n, dt):
    return _segment_jtraj(q0, qd0, p1, p2, n, dt, rest=True)


#: Interpolation of ``mode="via_points"``: name -> f(q_r, qd_r, next via point, the one after,
#: ticks, dt) -> (q, qd, qdd) of shape (ticks, n_joints), the reference of the next ticks.
INTERPOLATIONS = {
    "jtraj": _segment_jtraj,
    "jtraj_rest": _segment_jtraj_rest,
}


#: Where each via-point segment starts (``mode="via_points"``): name -> description.
SEGMENT_STARTS = {
    "measured": "the measured joints and velocities at the via point (the plan starts where "
    "the arm is)",
    "reference": "the end of the previous segment (a continuous reference)",
}


class ViaPoints(ControlRate):
    """Reference of every tick: the model at each via point, jtraj in between."""

    def __init__(
        self, model, history, need_novelty, interpolation, segment_start, stride, dt, qd0
    ) -> None:
        self.model = model
        self.from_measured = segment_start == "measured"
        self.h = history.copy()
        self.need_novelty = need_novelty if callable(getattr(model, "novelty", None)) else False
        self.interp = INTERPOLATIONS[interpolation]
        self.stride = stride
        self.dt = dt
        self.q_r = history[-1].copy()
        self.qd_r = qd0.copy()
        self.buf = None
        self.i = stride
        self.started = False

    def _plan(self, measured: np.ndarray, measured_qd):
        if self.started:
            self.h[:-1] = self.h[1:]
            self.h[-1] = measured
            if self.from_measured:
                self.q_r = measured.copy()
                if measured_qd is not None:
                    self.qd_r = measured_qd.copy()
        self.started = True
        p1 = np.array(self.model.predict_next(self.h), dtype=float).ravel()
        nov = measure_novelty(self.model, self.h, self.need_novelty)
        if p1.shape != self.q_r.shape or not np.all(np.isfinite(p1)):
            return p1, nov
        ahead = np.vstack([self.h[1:], p1[None, :]])
        p2 = np.array(self.model.predict_next(ahead), dtype=float).ravel()
        if p2.shape != self.q_r.shape or not np.all(np.isfinite(p2)):
            return p2, nov
        self.buf = self.interp(self.q_r, self.qd_r, p1, p2, self.stride, self.dt)
        self.i = 0
        return None, nov

    def next(self, measured: np.ndarray, measured_qd=None):
        nov = None
        if self.i == self.stride:
            bad, nov = self._plan(measured, measured_qd)
            if bad is not None:
                return bad, None, None, nov
        q, qd, qdd = (a[self.i] for a in self.buf)
        self.i += 1
        if self.i == self.stride:
            self.q_r, self.qd_r = q, qd
        return q, qd, qdd, nov
