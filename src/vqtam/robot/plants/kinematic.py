"""A kinematic arm: it goes to a neighbourhood of each setpoint.

The paper's robot "moves to a neighborhood of the target position" (section 3.1). This plant
models exactly that and nothing more: after ``command(theta)`` the measured joints are
theta + e with e ~ N(0, tracking_std^2) independently per joint, drawn from the plant's own
seeded generator. The arm is any toolbox model or its name
(:func:`vqtam.robot.plants.arms.resolve_arm`:
``"Puma560"``, ``"Panda"``, ``"UR5"``, ...), whose joint limits the plant enforces;
:class:`KinematicPuma` is the PUMA 560 preset. Time is simulated: each command advances the
plant clock by ``period`` seconds, so runs are deterministic.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import as_generator, check_real
from .arms import arm_name, joint_limits, nominal_pose, resolve_arm
from .joint_units import per_joint
from .plant import ArmPlant, Measurement, check_reference

__all__ = ["KinematicArm", "KinematicPuma"]


class KinematicArm(ArmPlant):
    """Simulated arm that reaches each setpoint up to a Gaussian tracking error.

    Parameters
    ----------
    robot : str or roboticstoolbox robot, default="Puma560"
        The arm: a name of :data:`vqtam.robot.plants.arms.ARM_NAMES` or a toolbox model.
    tracking_std_deg : float, default=0.5
        Standard deviation of the tracking error of every joint, degrees (the only quantity
        given in degrees; stored in radians as ``tracking_std``); a prismatic joint gets the
        same number in millimetres (:func:`vqtam.robot.plants.joint_units.per_joint`).
    random_state : None, int or numpy.random.Generator
        Seed of the tracking error.
    period : float, default=1.0
        Simulated seconds per command (the timestamps of the measurements).
    q0 : array_like, shape (n_joints,), optional
        Initial joint angles, radians; default the model's named pose (``qn``, else ``qr``).
    dt : float, default=1e-3
        Seconds per control tick of :meth:`track` (the dense loop's time base).

    Examples
    --------
    >>> from vqtam.robot import KinematicArm
    >>> plant = KinematicArm("Panda", random_state=0)
    >>> plant.command(plant.read().q + 0.1)
    >>> plant.read().q.shape
    (7,)
    """

    def __init__(
        self,
        robot: Any = "Puma560",
        tracking_std_deg: float = 0.5,
        random_state: Any = None,
        period: float = 1.0,
        q0=None,
        dt: float = 1e-3,
    ) -> None:
        self.dt = check_real(dt, "dt", low=0.0, low_open=True)
        self.tracking_std_deg = check_real(tracking_std_deg, "tracking_std_deg", low=0.0)
        self.tracking_std = float(np.deg2rad(self.tracking_std_deg))
        self.period = check_real(period, "period", low=0.0, low_open=True)
        self._rng = as_generator(random_state)
        arm = resolve_arm(robot)
        self.robot_name = arm_name(arm)
        self._set_arm(arm, arm.n, joint_limits(arm))
        # per joint: the std in rad, and the same number in mm on a prismatic joint
        # (vqtam.robot.plants.joint_units.per_joint); a scalar for an all-revolute arm
        self._std = (
            per_joint(self.tracking_std, self.prismatic)
            if np.any(self.prismatic)
            else self.tracking_std
        )
        self._q = self.validate_setpoint(nominal_pose(self._robot) if q0 is None else q0, "q0")
        self._t = 0.0
        self.n_commands = 0
        self._speed_cap: np.ndarray | None = None

    def __repr__(self) -> str:
        return (
            f"KinematicArm({self.robot_name!r}, tracking_std_deg={self.tracking_std_deg!r}, "
            f"period={self.period!r})"
        )

    @property
    def exact_readings(self) -> bool:
        """Whether readings equal the setpoints exactly (``tracking_std_deg=0``): the echo
        rule of the supervisor leaves such a plant alone."""
        return self.tracking_std == 0.0

    def command(self, setpoint) -> None:
        """Go to ``setpoint`` (n_joints,), radians; measured: setpoint + N(0, std^2).

        The command takes ``period`` seconds, or longer under :meth:`limit_speed` (the
        implied motion, a straight joint-space line at constant speed, within the cap).
        """
        sp = self.validate_setpoint(setpoint)
        duration = self._duration(self._q, sp)
        if self.tracking_std:
            self._q = sp + self._rng.normal(0.0, self._std, self._n)
        else:
            self._q = sp
        self._t += duration
        self.n_commands += 1

    def _duration(self, q_from, q_to) -> float:
        if self._speed_cap is None:
            return self.period
        dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
        return max(self.period, float(np.max(dq / (0.9 * self._speed_cap))))

    def planned_peak_speed(self, q_from, q_to) -> np.ndarray:
        """Joint speeds, rad/s (n_joints,), of the implied motion q_from -> q_to of a command."""
        dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
        return dq / self._duration(q_from, q_to)

    def limit_speed(self, qd_max) -> None:
        """Make every later command last long enough that its implied motion stays within
        90 % of ``qd_max`` (rad/s per joint; None: ``period`` per command)."""
        self._speed_cap = None if qd_max is None else np.asarray(qd_max, dtype=float).copy()

    def track(self, q_ref, qd_ref=None, qdd_ref=None) -> None:
        """Follow a control-rate reference, one sample per tick of ``dt`` seconds.

        The kinematic peer of :meth:`vqtam.robot.DynamicPuma.track`: after the last tick the
        arm is at ``q_ref[-1]`` + N(0, std^2) (the feedforward is not needed to get there).

        Parameters
        ----------
        q_ref : array_like, shape (n_ticks, n_joints) or (n_joints,)
            Reference joint angles, radians, inside the joint limits.
        qd_ref, qdd_ref : array_like, same shape as ``q_ref``, optional
            Reference velocities and accelerations (checked, not used).
        """
        q, _, _ = check_reference(self, q_ref, qd_ref, qdd_ref)
        sp = q[-1].copy()
        if self.tracking_std:
            sp = sp + self._rng.normal(0.0, self._std, self._n)
        self._q = sp
        self._t += len(q) * self.dt
        self.n_commands += 1

    def read(self, timeout: float | None = None) -> Measurement:
        """The state reached by the last command (the same timestamp until the next one)."""
        return Measurement(self._q.copy(), self._t)

    def reset(self, q) -> None:
        """Place the arm at ``q`` (n_joints,) exactly, as an operator positioning it."""
        self._q = self.validate_setpoint(q, "q")
        self._t += self.period


class KinematicPuma(KinematicArm):
    """The PUMA 560 preset of :class:`KinematicArm` (the paper's robot).

    Parameters
    ----------
    tracking_std_deg, random_state, period, q0, dt
        As for :class:`KinematicArm`; the arm is the toolbox's ``Puma560``.

    Examples
    --------
    >>> import numpy as np
    >>> from vqtam.robot import KinematicPuma
    >>> plant = KinematicPuma(tracking_std_deg=0.5, random_state=0)
    >>> plant.command(plant.read().q + 0.1)
    >>> m = plant.read()
    >>> m.q.shape, m.timestamp
    ((6,), 1.0)
    """

    def __init__(
        self,
        tracking_std_deg: float = 0.5,
        random_state: Any = None,
        period: float = 1.0,
        q0=None,
        dt: float = 1e-3,
    ) -> None:
        super().__init__("Puma560", tracking_std_deg, random_state, period, q0, dt)

    def __repr__(self) -> str:
        return f"KinematicPuma(tracking_std_deg={self.tracking_std_deg!r}, period={self.period!r})"
