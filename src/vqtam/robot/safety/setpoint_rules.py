"""The supervisor's rules on a setpoint, before it is sent (and the geometry both sides share).

A mixin of :class:`~vqtam.robot.Supervisor`: ``invalid_setpoint``, ``novelty``, ``joint_limit``,
``velocity``, ``speed`` (per control period) and the swept ``collision`` rule, in that order;
the joint-limit and collision checks are used on measurements too. Thresholds: the
supervisor's module docstring.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arm_collision import collision_model
from .novelty_kinds import KINDS
from .rules import Stop, _deg, speed_stop

__all__ = ["SPEED_POLICIES", "SetpointRules"]

#: What the supervisor does with a setpoint whose motion would be faster than the speed limits
#: (``speed_policy``): name -> what happens.
SPEED_POLICIES = {
    "stop": "refuse it (stop 'speed') before it is sent",
    "scale": "let the plant stretch the motion in time to the speed and torque limits",
}


def _other(obstacle) -> str:
    text = str(obstacle)
    return text if text.endswith("(self-collision)") else f"obstacle {text}"


class SetpointRules:
    """Mixin of :class:`~vqtam.robot.Supervisor`: the rules before a setpoint is sent."""

    def _limits(self, q: np.ndarray, what: str) -> Stop | None:
        if self.qlim_ is None:
            return None
        lo, hi = self.qlim_
        out = (q < lo) | (q > hi)
        if not out.any():
            return None
        bad = np.flatnonzero(out)
        if not bad.size:
            return None
        j = bad[0]
        margin, p = self.limit_margin_[j], self.prismatic_[j]
        side, lim = ("lower", lo[j] - margin) if q[j] < lo[j] else ("upper", hi[j] + margin)
        return Stop(
            "joint_limit",
            f"{what} joint {j + 1} = {_deg(q[j], p)} is within {_deg(margin, p)} of (or "
            f"beyond) its {side} limit {_deg(lim, p)}",
        )

    def _setup_speed(self, plant) -> None:
        """The planned-motion speed rule of a run: with ``"scale"`` the plant stretches its
        motions (``plant.limit_speed``), with ``"stop"`` its plan is judged before sending."""
        cap = self.max_joint_speed_
        limit = getattr(plant, "limit_speed", None)
        self.speed_policy_ = self.speed_policy if cap is not None else None
        if callable(limit):
            limit(cap if self.speed_policy == "scale" else None)
        elif self.speed_policy == "scale":
            self.speed_policy_ = "stop"  # a plant that cannot stretch its motions
        plan = getattr(plant, "planned_peak_speed", None)
        self._plan = plan if callable(plan) and cap is not None else None

    def _collision_model(self, wants_self: bool) -> Any:
        """The run's collision model
        (:func:`~vqtam.robot.safety.arm_collision.collision_model`)."""
        if self.robot_ is None or not (self.obstacles or wants_self):
            return None
        model, self.collision_model_ = collision_model(
            self.robot_,
            self.obstacles,
            self.link_radius,
            self.geometry,
            self.self_collision,
            self.samples_per_link,
        )
        return model

    def collision(
        self, q: np.ndarray, what: str = "configuration", q_from: np.ndarray | None = None
    ) -> Stop | None:
        """The collision rule on ``q`` (n_joints,), radians, swept from ``q_from`` if given.

        The point check of ``q`` alone when ``q_from`` is None or ``swept=False``.
        """
        if self.skeleton_ is None:
            return None
        hit = self.skeleton_.sweep(q_from, q, self._spacing)
        if hit is None:
            return None
        p = hit.point
        where = "" if hit.s == 1.0 else f", {hit.s:.0%} of the way from the previous one"
        return Stop(
            "collision",
            f"{what}: {hit.label} at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m is "
            f"{hit.distance:.3f} m from {_other(hit.obstacle)} (clearance "
            f"{self.link_radius:.3f} m){where}",
        )

    def _start_hint(self) -> str:
        """At the start of a run (first 5 checks): is the map too small, what to change."""
        from ...sizing import sizing_hint

        if getattr(self, "_n_checked", 0) > 5:
            return ""
        hint = sizing_hint(getattr(self, "_model", None))
        return f" at step {self._n_checked}: {hint}" if hint else ""

    def _novelty(self, novelty) -> Stop | None:
        """The novelty rule: one distance, or (rad, m) per kind on an arm with both kinds."""
        thr = self.novelty_threshold_
        if np.ndim(thr) == 1:  # mixed arm: the revolute and prismatic parts judged apart
            nov = np.asarray(novelty, dtype=float)
            if nov.shape != (2,):  # the loop measures what novelty_request asks for
                raise ValueError(
                    "novelty on an arm with revolute and prismatic joints must be the pair "
                    f"(revolute rad, prismatic m) of novelty_request, got {novelty!r}"
                )
            over = np.flatnonzero(~np.isfinite(nov) | (nov > thr))
            if not over.size:
                return None
            k = over[0]
            kind = KINDS[k][0]
            return Stop(
                "novelty",
                f"the measured history's {kind} part is {_deg(nov[k], k == 1)} from its winner, "
                f"above the {kind} novelty threshold {_deg(thr[k], k == 1)}" + self._start_hint(),
            )
        if np.isfinite(novelty) and novelty <= thr:
            return None
        if getattr(self, "novelty_unit_", "rad") == "m":
            far = f"{1e3 * novelty:.2f} mm from its winner, above the novelty threshold "
            far += f"{1e3 * thr:.2f} mm"
        else:
            far = f"{novelty:.4f} rad from its winner, above the novelty threshold "
            far += f"{thr:.4f} rad"
        return Stop("novelty", f"the measured history is {far}" + self._start_hint())

    def check_setpoint(self, setpoint: np.ndarray, novelty: float | None = None) -> Stop | None:
        """Rules before commanding ``setpoint`` (n_joints,); None if it may be sent.

        ``novelty`` is the distance of the current (measured) delay vector to its winner,
        computed by the loop when :attr:`needs_novelty`; on an arm with both joint kinds the
        pair (revolute rad, prismatic m) of :attr:`novelty_request`.
        """
        sp = np.asarray(setpoint, dtype=float)
        self._n_checked = getattr(self, "_n_checked", 0) + 1
        if sp.shape != (self.n_joints_,) or not np.isfinite(sp).all():
            return Stop(
                "invalid_setpoint",
                f"the model produced {np.array2string(sp, precision=4)} instead of "
                f"{self.n_joints_} finite joint angles",
            )
        if self.novelty_threshold_ is not None and novelty is not None:
            stop = self._novelty(novelty)
            if stop is not None:
                return stop
        stop = self._limits(sp, "setpoint")
        if stop is not None:
            return stop
        if self.max_joint_step_ is not None:
            step = np.abs(sp - self._last_setpoint)
            over = np.flatnonzero(step > self.max_joint_step_)
            if over.size:
                j = over[0]
                return Stop(
                    "velocity",
                    f"setpoint joint {j + 1} moves {_deg(step[j], self.prismatic_[j])} in one "
                    f"step, above the bound {_deg(self.max_joint_step_[j], self.prismatic_[j])}",
                )
        if self.max_joint_speed_ is not None and self.period_ is not None:
            stop = speed_stop(
                np.abs(sp - self._last_setpoint) / self.period_,
                self.max_joint_speed_,
                "setpoint",
                self.prismatic_,
            )
            if stop is not None:
                return stop
        elif getattr(self, "_plan", None) is not None:  # the motion the plant will make
            stop = speed_stop(
                self._plan(self._last_setpoint, sp), self.max_joint_speed_, "plan", self.prismatic_
            )
            if stop is not None:
                return stop
        stop = self.collision(sp, "setpoint", self._last_setpoint)
        if stop is not None:
            return stop
        self._last_setpoint = sp
        return None
