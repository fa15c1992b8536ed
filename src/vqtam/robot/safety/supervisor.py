"""The safety supervisor of the reproduction loop.

The paper's loop is safe by construction in one way: "a trajectory only continues to be
reproduced if the feedback pathway exists" (section 3.1). :class:`Supervisor` makes that
explicit and adds the checks a real cell needs. Every step of :func:`vqtam.robot.reproduce` asks
it twice, so that a fault stops the loop within the step in which it appears:

before a setpoint is commanded (:meth:`Supervisor.check_setpoint`)
    ``invalid_setpoint`` (NaN or wrong length from the model), ``novelty`` (the measured
    history is far from anything learned), ``joint_limit``, ``velocity`` (the step from the
    previous setpoint is too large), ``speed`` (the step, per second of the plant's control
    period, is above the arm's joint speed limits), ``collision`` (the arm anywhere along
    the motion from the previous setpoint, :mod:`vqtam.robot.safety.collision`);
after the measurement is read (:meth:`Supervisor.check_measurement`)
    ``feedback_timeout`` (no measurement within ``timeout``; the loop enforces the timeout
    itself, :mod:`vqtam.robot.loop.watchdog`), ``invalid_measurement`` (not a measurement, NaN,
    wrong length or type), ``stale_measurement`` (timestamp not newer than the last one),
    ``joint_limit``, ``speed`` (measured joint speeds above the limits), ``frozen_measurement``
    (commanded to move, measured no motion), ``tracking`` (the arm too far from the setpoint
    it was given), ``echoed_measurement`` (the reading is the setpoint sent, exactly, again
    and again: a driver returning its command), ``collision`` (the arm along its measured
    motion);
around every command (the loop, :mod:`vqtam.robot.loop.watchdog`)
    ``command_timeout`` (a driver's ``command``/``track`` did not return within
    ``command_timeout``).

The rules on a setpoint live in :mod:`vqtam.robot.safety.setpoint_rules`, those on a measurement
in :mod:`vqtam.robot.safety.motion_rules`, the resolution of
``"auto"`` thresholds in :mod:`vqtam.robot.safety.thresholds`, and the preparation of one run
(:meth:`Supervisor.reset`, the thresholds in force; :meth:`Supervisor.info`, their record in the
log) in :mod:`vqtam.robot.safety.run_setup`. This module holds the parameters and their checks.

A rejected setpoint is never sent; the loop then holds the last safe setpoint (the one whose
measurement was accepted last) and records the :class:`Stop`.

Thresholds
----------
joint limits
    the plant's ``qlim`` shrunk by ``limit_margin`` on both sides.
collision
    ``geometry="mesh"`` (default): the arm's collision model
    (:mod:`vqtam.robot.plants.arm_geometry`: capsules containing the link meshes, pedestal and tool
    included; the MuJoCo scene collides the same capsules) closer than ``link_radius`` (the
    clearance) to an obstacle, or two non-adjacent links touching (``self_collision``), at
    the configuration and (``swept=True``) at configurations along the joint-space segment
    from the previous one, so close that no point of the arm moves more than
    ``sweep_spacing`` / 2 (default ``link_radius`` / 2) from a checked one
    (:mod:`vqtam.robot.safety.arm_collision`, with the proof). ``geometry="skeleton"``: the old
    model, the polyline through the frame origins with radius ``link_radius``
    (:mod:`vqtam.robot.safety.collision`; also used for an arm with a prismatic joint).
speed
    ``max_joint_speed``, rad/s per joint; ``"auto"``: the plant's ``qd_max`` or its toolbox
    model's ``qdlim`` when it has them (the PUMA 560 model has none: give
    :data:`PUMA560_JOINT_SPEED` or your arm's figures). Setpoints are checked per tick when
    the loop runs at a fixed period (``reproduce_dense``); measurements by their ``qd`` or
    their change over the time between timestamps.
frozen measurement
    a joint whose measurement has not changed (by more than ``frozen_tol``) in
    ``frozen_readings`` consecutive readings while the setpoints sent since its last change
    moved it by more than ``frozen_motion``: a frozen encoder, or an arm that cannot move.
echo
    ``echo_readings`` consecutive readings equal to the setpoint sent, bit for bit on every
    joint, while commanded to move; ``"auto"``: 3 for a driver, off for vqtam's simulators
    (the ideal kinematic arm reads its setpoints exactly by design).
command timeout
    ``command_timeout``, wall seconds a ``command``/``track`` of a driver may take (the
    slowest legitimate motion of one step); vqtam's simulators are called directly.
tracking
    ``max_tracking_error``: |measured - setpoint| on any joint after the plant was told to
    go there (None: off; the log records the largest error anyway, ``meta`` key
    ``max_tracking_error_seen``).
velocity
    ``max_joint_step``, radians per step, on every joint; ``"auto"``: ``velocity_factor``
    times the largest joint step between consecutive states the model was trained on (when
    it exposes ``training_sequences_``), plus ``velocity_margin``.
novelty
    the distance of the delay vector x_in to its winner (``model.novelty``, eq. 6 metric)
    above ``novelty_threshold``; ``"auto"``: ``novelty_factor`` times the training
    quantisation error (``model.estimator_.quantization_error_``, the mean distance of the
    training inputs to their winners) plus ``novelty_margin``, which covers the tracking and
    measurement noise a quantisation error of nearly zero would not. On an arm with both
    revolute and prismatic joints the two kinds are judged apart, never summed: the residual
    to the (eq. 6) winner is split by joint kind and the rule stops when its revolute part
    exceeds the revolute threshold (rad) or its prismatic part the prismatic one (m); each
    ``"auto"`` threshold from its own kind's training error, the margin x rad / x mm
    (:mod:`vqtam.robot.safety.novelty_kinds`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..._validation import check_choice, check_int, check_real
from ..plants.obstacles import Obstacle, parse_obstacle
from .motion_rules import MotionRules
from .rules import STOP_REASONS, Stop
from .run_setup import RunSetup
from .setpoint_rules import SPEED_POLICIES, SetpointRules
from .thresholds import check_positive

__all__ = ["PUMA560_JOINT_SPEED", "STOP_REASONS", "Stop", "Supervisor"]

#: Joint speed limits of the PUMA 560, rad/s (joints 1-6): the one place they are written
#: (every use reads this constant). docs/robot.md, "Joint speed limits", gives the source.
#: Longest ``timeout`` / ``command_timeout`` accepted, seconds (one day; a longer wait
#: overflows the thread waits, and is no deadline).
MAX_TIMEOUT = 86_400.0
#: Deadlines of the loop without a supervisor (the API default), seconds.
FEEDBACK_ONLY_TIMEOUT = 1.0
FEEDBACK_ONLY_COMMAND_TIMEOUT = 10.0
PUMA560_JOINT_SPEED = np.deg2rad([100.0, 95.0, 100.0, 150.0, 130.0, 110.0])

#: Collision models of the supervisor: name -> what the arm is.
GEOMETRIES = {
    "mesh": "capsules containing the link meshes (vqtam.robot.plants.arm_geometry)",
    "skeleton": "the polyline through the frame origins, with radius link_radius",
}


class Supervisor(SetpointRules, MotionRules, RunSetup):
    """Safety rules of the reproduction loop (see the module docstring).

    Parameters
    ----------
    timeout : float or None, default=1.0
        Seconds (wall clock) a ``read`` may take, in (0, 86400]; None: only a missing
        measurement counts.
    check_timestamps : bool, default=True
        Stop on a measurement whose timestamp is not newer than the previous one.
    limit_margin : float or None, default=2 deg (in radians)
        Setpoints and measurements must stay this far inside the joint limits; None: off.
    obstacles : sequence of Obstacle or spec strings, default=()
        E.g. ``["floor:z=0.1", "sphere:0.5,0,0.3,0.1"]``.
    link_radius : float, default=0.05
        Clearance between the arm's geometry and an obstacle, metres (the skeleton's radius
        with ``geometry="skeleton"``).
    samples_per_link : int, default=4
        Points tested per link.
    max_joint_step : float, array of shape (n_joints,), "auto" or None, default="auto"
        Bound on |setpoint(t) - setpoint(t - 1)| per joint, radians.
    velocity_factor : float, default=1.5
    velocity_margin : float, default=2 deg (in radians)
    novelty_threshold : float, pair of floats, "auto" or None, default="auto"
        Bound on the distance to the winner, units of the states (rad; m on an all-prismatic
        arm; on a mixed arm a pair (revolute rad, prismatic m), a single number refused,
        :func:`.thresholds.resolve_novelty`).
    novelty_factor : float, default=3.0
    novelty_margin : float, default=5 deg (in radians)
    swept : bool, default=True
        Check collisions along the motion between consecutive setpoints (and measurements),
        not only at them.
    sweep_spacing : float, optional
        Largest motion of any arm point between two checked configurations, metres; default
        ``link_radius`` (touching is then always caught).
    max_joint_speed : float, array of shape (n_joints,), "auto" or None, default="auto"
        Joint speed limits, rad/s.
    frozen_readings : int or None, default=1
        Unchanged readings of a joint commanded to move that stop the run; None: rule off.
    frozen_motion : float, default=0.5 deg (in radians)
        Commanded motion since a joint's last measured change that counts as "moving".
    frozen_tol : float, default=1e-9
        A change of a joint's reading by at most this (radians) is no change.
    max_tracking_error : float or None, default=None
        Bound on |measured - setpoint| per joint, radians.
    echo_readings : int, "auto" or None, default="auto"
        Consecutive readings equal to the setpoint sent (exactly) that stop the run.
    command_timeout : float or None, default=10.0
        Wall seconds a driver's ``command``/``track`` may take; None: no deadline.
    geometry : {"mesh", "skeleton"}, default="mesh"
        The arm's collision model (see the module docstring).
    self_collision : bool, default=True
        Stop when two non-adjacent links' capsules touch (``geometry="mesh"``; needs the
        plant's ``robot``).
    speed_policy : {"stop", "scale"}, default="stop"
        A setpoint whose planned motion (``plant.planned_peak_speed``) would exceed
        ``max_joint_speed``: refused before it is sent (``"stop"``, the default: nothing the
        user asked for is changed), or the plant stretches its motions in time to the speed
        and torque limits (``"scale"``, ``plant.limit_speed``; a plant that cannot falls
        back to ``"stop"``). The measured peak of every control tick is judged either way.

    Attributes
    ----------
    qlim_ : ndarray, shape (2, n_joints)
        Limits in force (plant limits minus margin), after :meth:`reset`.
    max_joint_step_ : ndarray or None
    novelty_threshold_ : float, ndarray of shape (2,) (rad, m on a mixed arm) or None
        The thresholds in force for the current run (None: rule off).
    """

    def __init__(
        self,
        *,
        timeout: float | None = 1.0,
        check_timestamps: bool = True,
        limit_margin: float | None = float(np.deg2rad(2.0)),
        obstacles: Sequence[Obstacle | str] = (),
        link_radius: float = 0.05,
        samples_per_link: int = 4,
        max_joint_step: Any = "auto",
        velocity_factor: float = 1.5,
        velocity_margin: float = float(np.deg2rad(2.0)),
        novelty_threshold: Any = "auto",
        novelty_factor: float = 3.0,
        novelty_margin: float = float(np.deg2rad(5.0)),
        swept: bool = True,
        sweep_spacing: float | None = None,
        max_joint_speed: Any = "auto",
        frozen_readings: int | None = 1,
        frozen_motion: float = float(np.deg2rad(0.5)),
        frozen_tol: float = 1e-9,
        max_tracking_error: float | None = None,
        echo_readings: Any = "auto",
        command_timeout: float | None = 10.0,
        geometry: str = "mesh",
        self_collision: bool = True,
        speed_policy: str = "stop",
    ) -> None:
        self.timeout = (
            None
            if timeout is None
            else check_real(timeout, "timeout", low=0.0, low_open=True, high=MAX_TIMEOUT)
        )
        self.check_timestamps = bool(check_timestamps)
        self.limit_margin = (
            None if limit_margin is None else check_real(limit_margin, "limit_margin", low=0.0)
        )
        if isinstance(obstacles, (str, Obstacle)):
            obstacles = [obstacles]
        self.obstacles = tuple(parse_obstacle(o) for o in obstacles)
        self.link_radius = check_real(link_radius, "link_radius", low=0.0)
        self.samples_per_link = int(samples_per_link)
        self.max_joint_step = max_joint_step
        self.velocity_factor = check_real(velocity_factor, "velocity_factor", low=0.0)
        self.velocity_margin = check_real(velocity_margin, "velocity_margin", low=0.0)
        self.novelty_threshold = novelty_threshold
        self.novelty_factor = check_real(novelty_factor, "novelty_factor", low=0.0)
        self.novelty_margin = check_real(novelty_margin, "novelty_margin", low=0.0)
        if not (max_joint_step is None or isinstance(max_joint_step, str)):
            self._check_positive(max_joint_step, "max_joint_step")
        if isinstance(max_joint_step, str) and max_joint_step != "auto":
            raise ValueError(
                f"max_joint_step must be a number, 'auto' or None, got {max_joint_step!r}"
            )
        if isinstance(novelty_threshold, str) and novelty_threshold != "auto":
            raise ValueError(
                f"novelty_threshold must be a number, 'auto' or None, got {novelty_threshold!r}"
            )
        if not (novelty_threshold is None or isinstance(novelty_threshold, str)):
            if np.ndim(novelty_threshold) == 1:  # (rad, m): an arm with both joint kinds
                for v in novelty_threshold:
                    check_real(v, "novelty_threshold", low=0.0, low_open=True)
            else:
                check_real(novelty_threshold, "novelty_threshold", low=0.0, low_open=True)
        self.swept = bool(swept)
        self.sweep_spacing = (
            None
            if sweep_spacing is None
            else check_real(sweep_spacing, "sweep_spacing", low=0.0, low_open=True)
        )
        self.max_joint_speed = max_joint_speed
        if isinstance(max_joint_speed, str) and max_joint_speed != "auto":
            raise ValueError(
                f"max_joint_speed must be a number, one per joint, 'auto' or None, got "
                f"{max_joint_speed!r}"
            )
        if not (max_joint_speed is None or isinstance(max_joint_speed, str)):
            self._check_positive(max_joint_speed, "max_joint_speed")
        if frozen_readings is not None:
            frozen_readings = check_int(frozen_readings, "frozen_readings", minimum=1)
        self.frozen_readings = frozen_readings
        self.frozen_motion = check_real(frozen_motion, "frozen_motion", low=0.0)
        self.frozen_tol = check_real(frozen_tol, "frozen_tol", low=0.0)
        self.max_tracking_error = (
            None
            if max_tracking_error is None
            else check_real(max_tracking_error, "max_tracking_error", low=0.0, low_open=True)
        )
        if isinstance(echo_readings, str) and echo_readings != "auto":
            raise ValueError(
                f"echo_readings must be a whole number >= 1, 'auto' or None, got {echo_readings!r}"
            )
        if not (echo_readings is None or isinstance(echo_readings, str)):
            echo_readings = check_int(echo_readings, "echo_readings", minimum=1)
        self.echo_readings = echo_readings
        self.command_timeout = (
            None
            if command_timeout is None
            else check_real(
                command_timeout, "command_timeout", low=0.0, low_open=True, high=MAX_TIMEOUT
            )
        )
        self.geometry = check_choice(geometry, "geometry", GEOMETRIES)
        self.speed_policy = check_choice(speed_policy, "speed_policy", SPEED_POLICIES)
        self.self_collision = bool(self_collision)

    _check_positive = staticmethod(check_positive)

    @classmethod
    def feedback_only(cls) -> Supervisor:
        """The minimum every loop keeps: stop on a missing or non-finite measurement/setpoint,
        or on a driver's read (command) that has not returned after
        :data:`FEEDBACK_ONLY_TIMEOUT` (:data:`FEEDBACK_ONLY_COMMAND_TIMEOUT`) seconds: the
        loop's watchdog; vqtam's own simulators are called directly, at no cost."""
        return cls(
            timeout=FEEDBACK_ONLY_TIMEOUT,
            check_timestamps=False,
            limit_margin=None,
            max_joint_step=None,
            novelty_threshold=None,
            max_joint_speed=None,
            frozen_readings=None,
            echo_readings=None,
            command_timeout=FEEDBACK_ONLY_COMMAND_TIMEOUT,
            self_collision=False,
        )

    def __repr__(self) -> str:
        obs = ", ".join(str(o) for o in self.obstacles)
        return (
            f"Supervisor(timeout={self.timeout!r}, limit_margin={self.limit_margin!r}, "
            f"obstacles=[{obs}], max_joint_step={self.max_joint_step!r}, "
            f"novelty_threshold={self.novelty_threshold!r}, swept={self.swept!r}, "
            f"max_joint_speed={self.max_joint_speed!r}, frozen_readings={self.frozen_readings!r}, "
            f"max_tracking_error={self.max_tracking_error!r}, "
            f"echo_readings={self.echo_readings!r}, command_timeout={self.command_timeout!r})"
        )

    # the rules: check_setpoint, collision (vqtam.robot.safety.setpoint_rules);
    # check_measurement and the measured motion (vqtam.robot.safety.motion_rules);
    # one run: needs_novelty, reset, info (vqtam.robot.safety.run_setup)
