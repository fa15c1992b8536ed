"""The supervisor's preparation of one run: the thresholds in force and their record in the log.

A mixin of :class:`~vqtam.robot.Supervisor`, like its rules: :meth:`RunSetup.reset` turns the
parameters the supervisor was built with (numbers, ``None`` or ``"auto"``; their checks and
meaning: :mod:`vqtam.robot.safety.supervisor`) into the values in force for one run, from the
plant (joint limits, which joints are prismatic, speed limits, whether its ``read`` is a
simulator's) and the model (the training steps and quantisation error,
:mod:`vqtam.robot.safety.thresholds`), and clears the state the rules keep across readings;
:meth:`RunSetup.info` is what the log's metadata records of them. Like the sklearn estimators'
``fit``, the values in force end in ``_``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..plants.joint_units import per_joint, prismatic_joints
from . import thresholds as th
from .novelty_kinds import split_for
from .rules import resolve_speed
from .thresholds import check_qlim, resolve_echo, resolve_novelty, resolve_step

__all__ = ["RunSetup"]


class RunSetup:
    """Mixin of :class:`~vqtam.robot.Supervisor`: one run's thresholds and state."""

    @property
    def needs_novelty(self) -> bool:
        """Whether the loop must compute the novelty of each history."""
        return getattr(self, "novelty_threshold_", None) is not None

    @property
    def novelty_request(self) -> Any:
        """What the loop's reference source measures: False (nothing), True (the novelty
        distance) or, on an arm with both joint kinds, the
        :class:`~vqtam.robot.safety.novelty_kinds.NoveltySplit` giving (rad, m) per kind."""
        split = getattr(self, "novelty_split_", None)
        return split if split is not None else self.needs_novelty

    def novelty_meta(self) -> Any:
        """The novelty threshold in force as the log's meta records it (a dict per kind on an
        arm with both kinds)."""
        thr = getattr(self, "novelty_threshold_", None)
        if thr is not None and np.ndim(thr) == 1:
            return {"revolute_rad": float(thr[0]), "prismatic_m": float(thr[1])}
        return thr

    def reset(
        self,
        plant: Any,
        model: Any,
        start_setpoint,
        start_timestamp: float | None,
        *,
        period: float | None = None,
    ) -> None:
        """Prepare for one run: resolve thresholds from the plant and the model.

        Parameters
        ----------
        plant : Plant
        model : object with ``predict_next``
        start_setpoint : array_like, shape (n_joints,)
            Where the arm starts: the reference of the first velocity check.
        start_timestamp : float or None
            Timestamp of the start measurement, if any.
        period : float, optional
            Seconds per setpoint when the plant runs at a fixed control period (the time base
            of the speed rule on setpoints).
        """
        self.n_joints_ = int(plant.n_joints)
        qlim = check_qlim(plant.qlim, self.n_joints_)  # NaN, inf, empty: refused
        # joint units: a scalar threshold in rad is X deg on a revolute joint, X mm on a
        # prismatic one (vqtam.robot.plants.joint_units.per_joint)
        pris = self.prismatic_ = prismatic_joints(plant, self.n_joints_)
        self.limit_margin_ = (
            None if self.limit_margin is None else per_joint(self.limit_margin, pris)
        )
        self.frozen_motion_ = per_joint(self.frozen_motion, pris)
        self.max_tracking_error_ = (
            None if self.max_tracking_error is None else per_joint(self.max_tracking_error, pris)
        )
        if self.limit_margin is None:
            self.qlim_ = None
        else:
            self.qlim_ = np.vstack([qlim[0] + self.limit_margin_, qlim[1] - self.limit_margin_])
        wants_self = self.self_collision and self.geometry == "mesh"
        self.robot_ = plant.robot if (self.obstacles or wants_self) else None
        if self.obstacles and self.robot_ is None:
            raise ValueError("collision checks need a kinematic model: plant.robot is None")
        step = self.max_joint_step
        if not (step is None or isinstance(step, str)):
            step = per_joint(step, pris)
        self.max_joint_step_ = resolve_step(
            step,
            model,
            self.n_joints_,
            self.velocity_factor,
            per_joint(self.velocity_margin, pris),
        )
        self.novelty_threshold_ = resolve_novelty(
            self.novelty_threshold, model, self.novelty_factor, self.novelty_margin, pris
        )
        self.novelty_off_ = th.novelty_off_reason(self.novelty_threshold, pris, model)
        self.novelty_unit_ = th.novelty_unit(pris)
        # on an arm with both kinds the loop measures the residual per kind (rad, m)
        self.novelty_split_ = (
            split_for(model, pris)
            if self.novelty_unit_ == "mixed" and self.novelty_threshold_ is not None
            else None
        )
        self.echo_readings_ = resolve_echo(self.echo_readings, plant)
        speed = self.max_joint_speed
        if not (speed is None or isinstance(speed, str)):
            speed = per_joint(speed, pris)
        self.max_joint_speed_ = resolve_speed(speed, plant, self.n_joints_)
        self.period_ = None if period is None else float(period)
        self.skeleton_ = self._collision_model(wants_self)
        self._spacing = (
            None if not self.swept else (self.sweep_spacing or max(self.link_radius, 1e-3))
        )
        self._last_setpoint = np.array(start_setpoint, dtype=float)
        self._last_timestamp = start_timestamp
        self._last_q = None
        self._frozen_count = np.zeros(self.n_joints_, dtype=int)
        self._frozen_ref = None  # per joint: the setpoint sent with its last measured change
        self._echo_count = 0
        self.max_tracking_error_seen_ = 0.0
        self.tracking_peak_ = np.zeros(self.n_joints_)
        self.max_following_error_seen_ = 0.0
        self.peak_speed_seen_ = np.zeros(self.n_joints_)
        self._setup_speed(plant)
        self._model, self._n_checked = model, 0  # for the sizing hint of an early novelty stop

    def info(self) -> dict[str, Any]:
        """The resolved thresholds of the new rules, for the log's metadata."""
        return {
            "max_joint_speed": (
                None if self.max_joint_speed_ is None else self.max_joint_speed_.tolist()
            ),
            "swept_collision": bool(self.swept and self.skeleton_ is not None),
            "collision_model": getattr(self, "collision_model_", None)
            if self.skeleton_ is not None
            else None,
            "frozen_readings": self.frozen_readings,
            "max_tracking_error": self.max_tracking_error,
            "echo_readings": self.echo_readings_,
            "command_timeout": self.command_timeout,
            "speed_policy": getattr(self, "speed_policy_", None),
            **({"novelty_rule": self.novelty_off_} if getattr(self, "novelty_off_", None) else {}),
        }
