r"""The MuJoCo PUMA 560 as a :class:`vqtam.robot.Plant`: servos, encoders, per-step collisions.

Every physics step (``dt``, 1 ms: the 1 kHz control step) runs

1. ``mj_step1``: kinematics and collision detection at the current state;
2. the **collision check**: any arm-obstacle pair closer than ``clearance`` (MuJoCo reports it
   as a contact because the obstacles carry ``margin = clearance``) starts a *protective stop*:
   the reference freezes at the position the encoders read, the servo brakes the arm there,
   and the command ends with :class:`ProtectiveStop` (reason ``"collision"``), so a thin
   obstacle between two setpoints is caught on the way, not only at the setpoints;
3. the **encoders**: each joint read as a whole number of counts
   (:data:`~vqtam.robot.plants.mujoco.model.ENCODER_COUNTS_PER_REV` per motor turn, through the
   gears) after Gaussian noise of ``encoder_noise_counts`` counts; velocity by differences,
   low-pass filtered (``velocity_cutoff_hz``);
4. the **servo**: computed torque with the *nominal* arm (no payload, nominal masses, no
   friction: the controller does not know the changes)
   :math:`\tau = M_0(\tilde q)(\ddot q_r + K_d(\dot q_r - \tilde{\dot q}) + K_p(q_r - \tilde q))
   + c_0 + g_0`, evaluated by ``mj_inverse`` on the nominal model, clipped at the published
   torque limits (:data:`~vqtam.robot.plants.mujoco.model.PUMA_TORQUE_LIMITS`);
5. ``mj_step2``: integrate (``implicitfast``: joint damping and the other velocity-dependent
   forces but the Coriolis terms implicit, as MuJoCo Menagerie's arms).

A command moves the reference from the last setpoint to the new one along a quintic during
``move_fraction * settle_time`` and holds it for the rest (as :class:`vqtam.robot.DynamicPuma`).
If at the end a joint is farther than ``max_following_error_deg`` (1.5 deg) from the
setpoint, the drive trips with reason ``"following_error"`` (the message gives the share of
steps at the torque limit): a payload the arm cannot carry is reported, never a silent run
off the path.

:meth:`MujocoPlant.track` takes a reference at the control rate instead (one sample per
physics step, as :meth:`vqtam.robot.DynamicPuma.track`), so :func:`vqtam.robot.reproduce_dense`
drives the MuJoCo arm through the same loop as the toolbox plants; the same collision check
runs at every step, and the following-error trip compares the arm with the reference of the
last tick.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...._validation import as_generator, check_real
from ..joint_units import format_joint, per_joint, prismatic_joints
from ..plant import Measurement, PhysicsPlant, check_reference
from .collision_watch import CollisionWatch, ProtectiveStop
from .servo import Servo
from .servo import quintic as _quintic

__all__ = ["MujocoPlant", "ProtectiveStop"]


class MujocoPlant(Servo, CollisionWatch, PhysicsPlant):
    """Any MuJoCo arm (hinge joints, one torque actuator each) under the servo of this module.

    The servo loop is :class:`~vqtam.robot.plants.mujoco.servo.Servo`'s, the collision check
    :class:`~vqtam.robot.plants.mujoco.collision_watch.CollisionWatch`'s; this class holds the
    plant interface (``command``, ``track``, ``read``, ``hold``) and the drive's trips.

    Parameters
    ----------
    model : mujoco.MjModel
        The simulated arm (payload, friction, obstacles included).
    nominal : mujoco.MjModel
        What the controller knows (same joints; no payload, no friction).
    torque_limits : array_like, shape (n_joints,)
        N m.
    counts_per_rad : array_like, shape (n_joints,) or None
        Encoder counts per joint radian (None: no quantisation).
    robot : toolbox robot or None
        For the supervisor's forward kinematics.
    Others
        As :class:`MujocoPuma`.
    """

    def __init__(
        self,
        model: Any,
        nominal: Any,
        torque_limits,
        counts_per_rad=None,
        robot: Any = None,
        *,
        bandwidth: float = 30.0,
        damping: float = 1.0,
        settle_time: float = 1.0,
        move_fraction: float = 0.7,
        encoder_noise_counts: float = 0.5,
        velocity_cutoff_hz: float = 100.0,
        max_following_error_deg: float | None = 1.5,
        q0=None,
        random_state: Any = 0,
        record: bool = False,
    ) -> None:
        import mujoco

        self._mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.nominal = nominal
        self._nd = mujoco.MjData(nominal)
        nominal.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self._n = int(model.nu)
        if model.nu != model.nv or model.nu == 0:
            raise ValueError(
                f"the MuJoCo plant needs one actuator per joint; the model has {model.nv} "
                f"degrees of freedom and {model.nu} actuators"
            )
        self._set_arm(robot, self._n, np.array(model.jnt_range[: self._n].T, dtype=float))
        self._prismatic = prismatic_joints(model, self._n)  # slide joints, with or without robot
        self._tau = np.broadcast_to(np.asarray(torque_limits, dtype=float), (self._n,)).copy()
        self._cpr = None if counts_per_rad is None else np.asarray(counts_per_rad, dtype=float)
        self.dt = float(model.opt.timestep)
        w = check_real(bandwidth, "bandwidth", low=0.0, low_open=True)
        z = check_real(damping, "damping", low=0.0)
        self._kp, self._kd = w * w, 2.0 * z * w
        self.settle_time = check_real(settle_time, "settle_time", low=self.dt)
        self.move_fraction = check_real(
            move_fraction, "move_fraction", low=0.0, high=1.0, low_open=True
        )
        self.encoder_noise_counts = check_real(
            encoder_noise_counts, "encoder_noise_counts", low=0.0
        )
        fc = check_real(velocity_cutoff_hz, "velocity_cutoff_hz", low=0.0, low_open=True)
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * fc * self.dt)
        self.max_following_error_deg = (
            None
            if max_following_error_deg is None
            else check_real(max_following_error_deg, "max_following_error_deg", low=0.0)
        )
        self._rng = as_generator(random_state)
        self.record = bool(record)
        self._watch_obstacles(model)
        q_start = self.validate_setpoint(
            (self._qlim[0] + self._qlim[1]) / 2 if q0 is None else q0, "q0"
        )
        self.reset(q_start)
        self.sim_time = 0.0
        self.wall_time = 0.0
        self.saturated_steps = 0
        self.n_steps = 0
        self._speed_cap: np.ndarray | None = None
        self._new_peaks()
        self.min_distance = np.inf
        self.trace: list[np.ndarray] = []

    # ------------------------------------------------------------------ Plant
    @property
    def torque_limits(self) -> np.ndarray | None:
        """The motors' torque limits, N m (n_joints,), or None (none: ``torque_limits=None``
        of :func:`~vqtam.robot.plants.mujoco.puma.plant_from_file`)."""
        return None if not np.all(np.isfinite(self._tau)) else self._tau.copy()

    def reset(self, q) -> None:
        """Place the arm at rest at ``q`` (n_joints,), radians; clears a protective stop."""
        q = self.validate_setpoint(q, "q")
        self.stopped: str | None = None
        d = self.data
        d.qpos[:] = q
        d.qvel[:] = 0.0
        d.ctrl[:] = 0.0
        self._mj.mj_forward(self.model, d)
        self._ref = q.copy()
        self._enc = self._encode(q)
        self._vel = np.zeros(self._n)

    def _new_peaks(self) -> None:
        """Start the peak speed and following error of a new command (rad/s, rad)."""
        self._peak_qd = np.zeros(self._n)
        self._peak_err = np.zeros(self._n)

    def _move_ticks(self, q_from: np.ndarray, q_to: np.ndarray) -> tuple[int, int]:
        """(all ticks, moving ticks) of a command: ``settle_time`` and ``move_fraction``,
        the move stretched to 90 % of the speed cap of :meth:`limit_speed`."""
        n = max(1, round(self.settle_time / self.dt))
        n_move = max(1, round(self.move_fraction * n))
        if self._speed_cap is not None:
            dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
            need = 1.875 * float(np.max(dq / (0.9 * self._speed_cap))) / self.dt
            longer = max(n_move, int(np.ceil(need - 1e-9)))
            n, n_move = n + longer - n_move, longer
        return n, n_move

    def planned_peak_speed(self, q_from, q_to) -> np.ndarray:
        """Peak joint speeds, rad/s (n_joints,), of the quintic ``command(q_to)`` would make
        from ``q_from`` (15/8 |dq| / T)."""
        _, n_move = self._move_ticks(q_from, q_to)
        dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
        return dq / self.dt if n_move <= 1 else 1.875 * dq / (n_move * self.dt)

    def limit_speed(self, qd_max) -> None:
        """Stretch every later ``command`` in time to peak at 90 % of ``qd_max`` (rad/s per
        joint; None: no cap). The torque limits are the actuators' (saturation counted)."""
        self._speed_cap = None if qd_max is None else np.asarray(qd_max, dtype=float).copy()

    def command(self, setpoint) -> None:
        """Move to ``setpoint`` along a quintic and settle (``settle_time`` seconds).

        Raises
        ------
        ProtectiveStop
            ``"collision"``: an obstacle came within the clearance (the arm is braked and held
            where it was); ``"following_error"``: the arm did not reach the setpoint.
        """
        sp = self.validate_setpoint(setpoint)
        if self.stopped is not None:
            raise ProtectiveStop(self.stopped, "the arm is in a protective stop")
        n, n_move = self._move_ticks(self._ref, sp)
        self._new_peaks()
        q, qd, qdd = _quintic(self._ref, sp, n_move, self.dt)
        if n > n_move:
            q = np.vstack([q, np.repeat(sp[None, :], n - n_move, axis=0)])
            pad = np.zeros((n - n_move, self._n))
            qd, qdd = np.vstack([qd, pad]), np.vstack([qdd, pad])
        sat0 = self.saturated_steps
        t0 = time.perf_counter()
        try:
            self._run(q, qd, qdd)
        finally:
            self.wall_time += time.perf_counter() - t0
        self._ref = sp
        self._check_following(sp, n, sat0, f"{n * self.dt:g} s")

    def track(self, q_ref, qd_ref=None, qdd_ref=None) -> None:
        """Track a reference given at the control rate: one sample per physics step (``dt``).

        The servo of :meth:`command`, fed the reference as it is: tick k drives the arm towards
        ``q_ref[k]`` with the feedforward ``qd_ref[k]``, ``qdd_ref[k]`` (as
        :meth:`vqtam.robot.DynamicPuma.track`). :meth:`read` then gives the encoders at the end
        of the last tick; a later :meth:`command` starts its quintic from ``q_ref[-1]``.

        Parameters
        ----------
        q_ref, qd_ref, qdd_ref : array_like
            As :func:`vqtam.robot.plants.plant.check_reference` (which raises ``ValueError`` for a
            sample outside the joint limits, non-finite, or arrays of mismatched shape):
            shape (n_ticks, n_joints) or (n_joints,); radians, rad/s, rad/s^2.

        Raises
        ------
        ProtectiveStop
            ``"collision"`` (checked at every physics step, as in :meth:`command`);
            ``"following_error"``: at the end of the last tick a joint is farther than
            ``max_following_error_deg`` from that tick's reference.
        """
        q, qd, qdd = check_reference(self, q_ref, qd_ref, qdd_ref)
        if self.stopped is not None:
            raise ProtectiveStop(self.stopped, "the arm is in a protective stop")
        sat0 = self.saturated_steps
        self._new_peaks()
        t0 = time.perf_counter()
        try:
            if len(q) == 1:  # the dense loop's case: one tick, without _run's buffers
                self._tick(q[0], qd[0], qdd[0])
            else:
                self._run(q, qd, qdd)
        finally:
            self.wall_time += time.perf_counter() - t0
        self._ref = q[-1].copy()
        self._check_following(q[-1], len(q), sat0, f"{len(q)} control tick(s)")

    def _check_following(self, target: np.ndarray, n: int, sat0: int, after: str) -> None:
        """Trip the drive if a joint is farther than the limit from ``target`` (radians)."""
        lim = self.max_following_error_deg
        err = np.abs(self.data.qpos - target)
        if lim is None:
            return
        # deg on revolute joints, the same number in mm on slide joints (joint_units.per_joint)
        bound = per_joint(np.deg2rad(lim), self._prismatic)
        over = np.flatnonzero(err > bound)
        if not over.size:
            return
        j = int(over[np.argmax(err[over] / bound[over])])
        p = bool(self._prismatic[j])
        share = (self.saturated_steps - sat0) / n
        self.stopped = "following_error"
        self._hold_here()
        raise ProtectiveStop(
            "following_error",
            f"joint {j + 1} is {format_joint(err[j], p)} from its setpoint after {after} "
            f"(limit {lim:g} {'mm' if p else 'deg'}); a motor was at its torque limit in "
            f"{share:.0%} of the steps",
        )

    def read(self, timeout: float | None = None) -> Measurement:
        """The encoders' reading (quantised, noisy) and the filtered velocity, sim-time stamped."""
        return Measurement(
            self._enc.copy(),
            self.sim_time,
            self._vel.copy(),
            self._peak_qd.copy(),
            self._peak_err.copy(),
        )

    def hold(self, setpoint) -> None:
        """After a stop: keep the arm where it is (brakes), or move to ``setpoint`` if free."""
        if self.stopped is not None:
            self._hold_here()
            return
        try:
            self.command(setpoint)
        except ProtectiveStop:
            pass
