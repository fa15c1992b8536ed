"""The supervisor's rules after a measurement is read: validity, freshness, the measured motion.

:meth:`MotionRules.check_measurement` runs, in order: ``feedback_timeout``,
``invalid_measurement``, ``stale_measurement``, ``joint_limit``, the rules on the measured
motion below, and the swept ``collision`` rule along the measured motion (the last two shared
with the setpoint rules, :mod:`vqtam.robot.safety.setpoint_rules`).

The rules on the measured motion judge a reading that is already a valid measurement
(:func:`~vqtam.robot.safety.rules.parse_reading`, inside the joint limits, fresh) by how the
arm moved since the last accepted one. They keep state across readings, so they are methods
of the supervisor (a mixin of :class:`~vqtam.robot.Supervisor`); the thresholds are described
in its module docstring.

``speed``
    measured joint speeds (``qd`` and the peak of every control tick since the command,
    ``qd_peak``, or the change over the time between timestamps: the kinematic plant's
    implied motion) above ``max_joint_speed_``;
``tracking``
    |measured - setpoint| above ``max_tracking_error``, and the largest following error of
    every control tick (``error_peak``) when the plant reports it;
``frozen_measurement``
    a joint that did not change in ``frozen_readings`` readings while commanded to move more
    than ``frozen_motion``;
``echoed_measurement``
    the reading equals the setpoint it was told to reach, bit for bit on every joint, in
    ``echo_readings_`` consecutive readings while commanded to move: a driver returning its
    command instead of its encoders (a real encoder is never exact to the last bit).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .rules import Stop, _deg, parse_reading, speed_stop

__all__ = ["MotionRules"]


class MotionRules:
    """Mixin of :class:`~vqtam.robot.Supervisor`: the rules after a measurement is read."""

    def check_measurement(self, measurement: Any, elapsed: float = 0.0) -> Stop | None:
        """Rules on a measurement read in ``elapsed`` wall seconds; None if it is accepted."""
        if measurement is None:
            return Stop(
                "feedback_timeout",
                "the plant returned no measurement"
                + (f" within {self.timeout:g} s" if self.timeout is not None else ""),
            )
        if self.timeout is not None and elapsed > self.timeout:
            return Stop(
                "feedback_timeout",
                f"the measurement took {elapsed:.3f} s, above the timeout {self.timeout:g} s",
            )
        q, problem = parse_reading(measurement, self.n_joints_)
        if problem is not None:
            return Stop("invalid_measurement", problem)
        ts = measurement.timestamp
        try:
            ts = float(ts)
        except (TypeError, ValueError):
            ts = float("nan")
        if not math.isfinite(ts):
            return Stop(
                "invalid_measurement", f"the measurement has timestamp {measurement.timestamp!r}"
            )
        if (
            self.check_timestamps
            and self._last_timestamp is not None
            and ts <= self._last_timestamp
        ):
            return Stop(
                "stale_measurement",
                f"measurement timestamp {ts:.6f} s is not newer than the previous "
                f"{self._last_timestamp:.6f} s (feedback interrupted)",
            )
        stop = self._limits(q, "measured")
        if stop is not None:
            return stop
        stop = self._measured_motion(q, measurement, ts)
        if stop is not None:
            return stop
        stop = self.collision(q, "measured arm", self._last_q)
        if stop is not None:
            return stop
        self._accept(q, ts)
        return None

    def _accept(self, q: np.ndarray, ts: float) -> None:
        if self._last_q is None:
            self._frozen_ref = self._last_setpoint.copy()
        self._last_q = q
        self._last_timestamp = ts

    def _measured_motion(self, q: np.ndarray, m: Any, ts: float) -> Stop | None:
        """Speed, tracking, echo and frozen-measurement rules on an otherwise valid reading."""
        stop = self._speed(q, m, ts)
        if stop is not None:
            return stop
        err = np.abs(q - self._last_setpoint)
        worst = int(err.argmax())
        self.max_tracking_error_seen_ = max(self.max_tracking_error_seen_, float(err[worst]))
        peak = getattr(self, "tracking_peak_", None)  # per joint: rad, or m (prismatic)
        self.tracking_peak_ = err.copy() if peak is None else np.maximum(peak, err)
        ticks = getattr(m, "error_peak", None)
        if ticks is not None:
            ticks = np.abs(np.asarray(ticks, dtype=float))
            self.max_following_error_seen_ = max(self.max_following_error_seen_, ticks.max())
            err = np.maximum(err, ticks)
            worst = int(np.argmax(err))
        bound = getattr(self, "max_tracking_error_", None)
        over = np.flatnonzero(err > bound) if bound is not None else ()
        if len(over):
            j, p = over[0], self.prismatic_[over[0]]
            return Stop(
                "tracking",
                f"measured joint {j + 1} is {_deg(err[j], p)} from its setpoint, above the "
                f"tracking bound {_deg(bound[j], p)} (the arm cannot follow: "
                "torque, payload or a blocked joint)",
            )
        stop = self._echo(q)
        if stop is not None:
            return stop
        return self._frozen(q)

    def _speed(self, q: np.ndarray, m: Any, ts: float) -> Stop | None:
        peak = getattr(m, "qd_peak", None)
        if peak is not None:
            peak = np.abs(np.asarray(peak, dtype=float))
            self.peak_speed_seen_ = np.maximum(self.peak_speed_seen_, peak)
        if self.max_joint_speed_ is None:
            return None
        if m.qd is not None or peak is not None:
            speed = np.zeros(self.n_joints_) if peak is None else peak
            if m.qd is not None:
                speed = np.maximum(speed, np.abs(np.asarray(m.qd, dtype=float)))
            return speed_stop(speed, self.max_joint_speed_, "measured", self.prismatic_)
        if self._last_q is not None and ts > self._last_timestamp:
            speed = np.abs(q - self._last_q) / (ts - self._last_timestamp)
            return speed_stop(speed, self.max_joint_speed_, "measured", self.prismatic_)
        return None

    def _echo(self, q: np.ndarray) -> Stop | None:
        if self.echo_readings_ is None:
            return None
        sp = self._last_setpoint
        before = self._last_q
        moving = before is None or bool(np.any(np.abs(sp - before) > self.frozen_tol))
        if moving and np.array_equal(q, sp):
            self._echo_count += 1
        elif moving:
            self._echo_count = 0
        if self._echo_count >= self.echo_readings_:
            return Stop(
                "echoed_measurement",
                f"the measurement equals the setpoint sent, exactly on every joint, in "
                f"{self._echo_count} consecutive readings while the arm was commanded to move "
                "(a driver returning its command instead of its encoders)",
            )
        return None

    def _frozen(self, q: np.ndarray) -> Stop | None:
        if self.frozen_readings is None or self._last_q is None:
            return None
        still = np.abs(q - self._last_q) <= self.frozen_tol
        if not still.any():  # every joint changed: the counts restart, nothing is frozen
            self._frozen_count = np.zeros(self.n_joints_, dtype=int)
            self._frozen_ref = self._last_setpoint.copy()
            return None
        count = np.where(still, self._frozen_count + 1, 0)
        ref = np.where(still, self._frozen_ref, self._last_setpoint)
        moved = np.abs(self._last_setpoint - ref)
        bad = np.flatnonzero((count >= self.frozen_readings) & (moved > self.frozen_motion_))
        if bad.size:
            j = bad[0]
            return Stop(
                "frozen_measurement",
                f"measured joint {j + 1} has not changed in {count[j]} readings while it was "
                f"commanded to move {_deg(moved[j], self.prismatic_[j])} (a frozen encoder or a "
                "stalled arm)",
            )
        self._frozen_count, self._frozen_ref = count, ref
        return None
