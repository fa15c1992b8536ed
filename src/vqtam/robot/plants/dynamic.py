r"""A dynamic arm: the toolbox's rigid-body dynamics under a joint controller at 1 kHz.

The simulated arm obeys

.. math:: \mathbf{M}(q)\ddot q + \mathbf{C}(q, \dot q)\dot q + \mathbf{g}(q)
          + \boldsymbol\tau_f(\dot q) = \boldsymbol\tau,

with every term from a roboticstoolbox-python model with dynamic parameters (for the PUMA 560
preset :class:`DynamicPuma`, Corke and Armstrong's: motor inertia reflected through the gears,
viscous and Coulomb friction; for :class:`DynamicArm` any model or name of
:func:`vqtam.robot.plants.arms.resolve_arm` whose links have masses: ``"Panda"``, ``"UR5"``, ...)
evaluated by its recursive Newton-Euler code (``rne``, the C implementation): M(q) column by
column from unit accelerations without gravity and velocity, as the toolbox's ``inertia`` does,
and the rest from one call at zero acceleration, as its ``accel`` does. The accelerations are
solved for by :func:`vqtam.robot.plants.small_solve.solve_small` (LAPACK's algorithm in one fixed
order, so the run is the same on every machine) and integrated by semi-implicit Euler at a fixed
step ``dt`` (1 ms), which handles the Coulomb
friction's discontinuity that makes the toolbox's variable-step ``fdyn`` crawl.

A whole move (all its ticks) runs in one compiled call,
:func:`vqtam.robot.plants.move_kernel.simulate_move`: the toolbox's C recursive Newton-Euler
ported line by line to numba, with the controller, the solve and the integration, giving the
bits of the tick-by-tick Python path through the toolbox's C (``kernel=False``,
:func:`vqtam.robot.plants.rigid_body.toolbox_move`; tested) about ten times faster
(``benchmarks/bench_dynamic.py``).

A joint whose model has no rotor inertia (motor inertia times gear ratio squared is zero, as in
the toolbox's UR and Panda models) gets ``armature`` kg m^2 of it in the arm and in the
controller's model alike (a real joint always has one; without it the UR5's M(q) is singular).

The controller runs at the same rate and knows only the *nominal* robot (no payload, nominal
masses and inertias, no friction), while the simulated arm carries the parametric changes
(:data:`CONTROLLERS`, :mod:`vqtam.robot.plants.controllers`):

- ``"computed_torque"``: tau = M0(q) (qdd_r + Kd (qd_r - qd) + Kp (q_r - q)) + C0 qd + g0,
  one nominal ``rne`` call;
- ``"pd_gravity"``: tau = Kp (q_r - q) + Kd (qd_r - qd) + g0(q).

The plant has two modes. Each :meth:`DynamicPuma.command` moves the reference from the previous
setpoint to the new one along the toolbox's quintic ``jtraj`` during ``move_fraction *
settle_time`` and holds it for the rest of ``settle_time`` (:mod:`vqtam.robot.plants.
quintic_move`); the measurement is the state at the end. With ``settle_time = dt`` a command
is one control step, a step reference without velocity feedforward.

:meth:`DynamicPuma.track` is the control-rate interface: it takes the reference itself, one
sample (position, and optionally velocity and acceleration feedforward) per control tick, as a
driver that streams setpoints at 1 kHz does (:func:`vqtam.robot.loop.dense.reproduce_dense`).
"""

from __future__ import annotations

import inspect
import time
from typing import Any

import numpy as np

from ..._validation import check_array, check_choice, check_real
from .arm_check import check_dynamics
from .arms import ArmUnavailableError, arm_name, joint_limits, nominal_pose, resolve_arm
from .controllers import CONTROLLERS, joint_gains
from .move_kernel import simulate_move
from .plant import Measurement, PhysicsPlant, check_reference
from .quintic_move import move_ticks, peak_speed, quintic_reference
from .rigid_body import (  # perturbed_*, _InverseDynamics: re-exported (their old home)
    _InverseDynamics,  # noqa: F401
    dynamic_models,
    perturbed_arm,
    perturbed_puma560,
    toolbox_move,
)
from .torque_limits import resolve_torque_limits

__all__ = ["CONTROLLERS", "DynamicArm", "DynamicPuma", "perturbed_arm", "perturbed_puma560"]

_MAX_SPEED = 100.0  # rad/s: a joint faster than this means the simulation blew up


def _jit_disabled() -> bool:
    from numba.core import config

    return bool(config.DISABLE_JIT)


class DynamicArm(PhysicsPlant):
    """Simulated arm with the toolbox's dynamics and a joint controller (1 kHz).

    Parameters
    ----------
    robot : str or roboticstoolbox DHRobot, default="Puma560"
        The arm: a name of :data:`vqtam.robot.plants.arms.ARM_NAMES` or a toolbox model whose links
        have dynamic parameters (the model given is copied, never changed).
    payload_kg : float, default=0.0
        Payload at the end-effector, kg (unknown to the controller).
    mass_error_pct, inertia_error_pct : float, default=0.0
        Error of every link's mass / inertia of the real arm against the controller's model,
        percent.
    friction : bool, default=False
        The arm has the toolbox's viscous and Coulomb friction (not compensated).
    controller : {"computed_torque", "pd_gravity"}, default="computed_torque"
    bandwidth : float, default=30.0
        Closed-loop natural frequency omega, rad/s, used for the default gains.
    damping : float, default=1.0
        Damping ratio zeta of the default gains.
    gains : (kp, kd), optional
        Explicit gains, arrays of shape (n_joints,): for computed torque in 1/s^2 and 1/s
        (default omega^2, 2 zeta omega); for PD + gravity in N m/rad and N m s/rad (default
        the same times the nominal inertia diagonal at ``q0``).
    dt : float, default=1e-3
        Integration and control step, seconds (1 kHz).
    settle_time : float, default=1.0
        Simulated time per command, seconds.
    move_fraction : float in (0, 1], default=0.7
        Part of ``settle_time`` during which the reference moves (quintic), the rest holds.
    q0 : array_like, shape (n_joints,), optional
        Initial joint angles, radians, at rest; default the model's named pose (``qn``, else
        ``qr``).
    payload_position : array_like, shape (3,), default=(0, 0, 0)
        Where the payload sits in the end-effector frame, metres.
    record : bool, default=False
        Keep the dense 1 kHz joint trajectory in :attr:`trace` (for figures).
    armature : float, default=0.01
        Rotor inertia, kg m^2, given to every joint the model leaves without one (arm and
        controller alike; the PUMA 560 has its own on every joint).
    torque_limits : "auto", array_like of shape (n_joints,), float or None, default="auto"
        Motor torque limits, N m: the controller's torque is clipped there at every tick and
        the clipped ticks are counted (``saturated_steps``). ``"auto"``: the model's
        (:func:`vqtam.robot.plants.torque_limits.model_torque_limits`: the PUMA 560's
        published maxima, Armstrong, Khatib and Burdick 1986; a URDF's ``effort``; the DH
        Panda's URDF twin's); an arm whose model has none, or placeholders (0, not finite, the
        same on every joint), is refused in one line
        (:class:`~vqtam.robot.plants.torque_limits.TorqueLimitsMissing`) unless they are given
        here. None: no limits, asked for explicitly (recorded in the log's meta).

    Attributes
    ----------
    sim_time : float
        Simulated seconds so far.
    wall_time : float
        Wall-clock seconds spent simulating.
    realtime_factor : float
        sim_time / wall_time (> 1: faster than real time).
    trace : list of ndarray, shape (n_steps, n_joints)
        With ``record=True``, the joint angles at every control step of each command.
    saturated_steps, n_steps : int
        Control ticks with a motor clipped at its torque limit, and all control ticks.
    kernel : bool
        Each move runs in one compiled kernel (:func:`vqtam.robot.plants.move_kernel.\
simulate_move`, the default); False: tick by tick in Python through the toolbox's C ``rne``
        (:func:`vqtam.robot.plants.rigid_body.toolbox_move`), the same bits several times slower,
        and the path taken under ``NUMBA_DISABLE_JIT=1``, where it is the faster one.
    """

    def __init__(
        self,
        robot: Any = "Puma560",
        payload_kg: float = 0.0,
        mass_error_pct: float = 0.0,
        inertia_error_pct: float = 0.0,
        friction: bool = False,
        controller: str = "computed_torque",
        bandwidth: float = 30.0,
        damping: float = 1.0,
        gains=None,
        dt: float = 1e-3,
        settle_time: float = 1.0,
        move_fraction: float = 0.7,
        q0=None,
        payload_position=(0.0, 0.0, 0.0),
        record: bool = False,
        armature: float = 0.01,
        torque_limits: Any = "auto",
    ) -> None:
        self.payload_kg = check_real(payload_kg, "payload_kg", low=0.0)
        self.mass_error_pct = check_real(
            mass_error_pct, "mass_error_pct", low=-100.0, low_open=True
        )
        self.inertia_error_pct = check_real(
            inertia_error_pct, "inertia_error_pct", low=-100.0, low_open=True
        )
        self.friction = bool(friction)
        self.controller = check_choice(controller, "controller", CONTROLLERS)
        self.bandwidth = check_real(bandwidth, "bandwidth", low=0.0, low_open=True)
        self.damping = check_real(damping, "damping", low=0.0)
        self.dt = check_real(dt, "dt", low=0.0, low_open=True)
        self.settle_time = check_real(settle_time, "settle_time", low=0.0, low_open=True)
        if self.settle_time < self.dt * (1 - 1e-9):
            raise ValueError(f"settle_time must be at least dt = {self.dt}, got {settle_time}")
        self.move_fraction = check_real(
            move_fraction, "move_fraction", low=0.0, high=1.0, low_open=True
        )
        self.record = bool(record)
        self.armature = check_real(armature, "armature", low=0.0)

        model = resolve_arm(robot)
        self.robot_name = arm_name(model)
        if not any(getattr(link, "m", 0.0) for link in getattr(model, "links", ())):
            raise ArmUnavailableError(
                f"robot {self.robot_name!r} has no dynamic parameters (every link mass is "
                "zero); use a kinematic plant or a model with masses (Puma560, Panda, UR3, UR5, "
                "UR10)"
            )
        check_dynamics(model, self.robot_name)  # masses, inertias, centres of mass: or refused
        if not hasattr(model, "payload") or not hasattr(model, "nofriction"):
            raise ArmUnavailableError(
                f"robot {self.robot_name!r}: the dynamic plant needs a toolbox DHRobot "
                f"(recursive Newton-Euler), got a {type(model).__name__}"
            )
        self._nominal_model, self._arm_model, ids, self._tables = dynamic_models(
            robot,
            self.armature,
            self.payload_kg,
            self.mass_error_pct,
            self.inertia_error_pct,
            self.friction,
            check_array(payload_position, "payload_position", ndim=1),
        )
        self._nominal_id, self._arm_id = ids
        self._copies: dict[str, Any] = {}
        self._set_arm(model, model.n, joint_limits(model))  # robot: the nominal parameters
        self._q = self.validate_setpoint(nominal_pose(model) if q0 is None else q0, "q0")
        self._qd = np.zeros(self._n)
        self._ref = self._q.copy()
        self._kp, self._kd = joint_gains(
            self.controller,
            self.bandwidth,
            self.damping,
            gains,
            self._n,
            lambda: self._nominal_model.inertia(self._q),
        )
        self.kernel = not _jit_disabled()
        self.sim_time = 0.0
        self.wall_time = 0.0
        self.trace: list[np.ndarray] = []
        self.torque_limits = resolve_torque_limits(torque_limits, model, self.robot_name, self._n)
        self.saturated_steps = 0
        self.n_steps = 0
        self._speed_cap: np.ndarray | None = None
        self._peaks = (np.zeros(self._n), np.zeros(self._n))

    def __repr__(self) -> str:
        return (
            f"DynamicArm({self.robot_name!r}, payload_kg={self.payload_kg!r}, "
            f"mass_error_pct={self.mass_error_pct!r}, "
            f"inertia_error_pct={self.inertia_error_pct!r}, friction={self.friction!r}, "
            f"controller={self.controller!r}, settle_time={self.settle_time!r})"
        )

    @property
    def nominal(self) -> Any:
        """The controller's model (toolbox DHRobot): nominal parameters, armature, no friction.

        This plant's own copy, made at first access; changing it does not change the
        simulation (which uses the parameters it was built with)."""
        return self._copy("nominal", self._nominal_model)

    @property
    def arm(self) -> Any:
        """The simulated arm (toolbox DHRobot, :func:`perturbed_arm`): this plant's own copy,
        as :attr:`nominal`."""
        return self._copy("arm", self._arm_model)

    def _copy(self, which: str, model: Any) -> Any:
        if which not in self._copies:
            import copy

            self._copies[which] = fresh = copy.deepcopy(model)
            tag = getattr(model, "_vqtam_arm", None)
            if tag:
                fresh._vqtam_arm = tag
            fresh.name = model.name
        return self._copies[which]

    # ------------------------------------------------------------------ Plant
    def command(self, setpoint) -> None:
        """Track a quintic from the last setpoint to ``setpoint`` for ``settle_time`` seconds
        (longer when :meth:`limit_speed` asks for it)."""
        sp = self.validate_setpoint(setpoint)
        n, n_move = move_ticks(self, self._ref, sp)
        ref = quintic_reference(self._ref, sp, n, n_move, self.dt)
        self._peaks = (np.zeros(self._n), np.zeros(self._n))
        t0 = time.perf_counter()
        self._simulate(ref)
        self.wall_time += time.perf_counter() - t0
        self._ref = sp

    def track(self, q_ref, qd_ref=None, qdd_ref=None) -> None:
        """Track a reference given at the control rate: one sample per control tick.

        Unlike :meth:`command`, which plans its own quintic and settles, the reference is taken
        as it is: tick k drives the arm towards ``q_ref[k]`` with the feedforward
        ``qd_ref[k]``, ``qdd_ref[k]`` (the controller's q_r, qd_r, qdd_r), during ``dt``.
        :meth:`read` then gives the state at the end of the last tick; a later
        :meth:`command` starts its quintic from ``q_ref[-1]``.

        Parameters
        ----------
        q_ref : array_like, shape (n_ticks, n_joints) or (n_joints,)
            Reference joint angles, radians, inside the joint limits.
        qd_ref, qdd_ref : array_like, same shape as ``q_ref``, optional
            Reference velocities (rad/s) and accelerations (rad/s^2); default zero.

        Raises
        ------
        ValueError
            A sample outside the joint limits, non-finite, or arrays of mismatched shape.
        FloatingPointError
            The simulation diverged.
        """
        q2, qd2, qdd2 = check_reference(self, q_ref, qd_ref, qdd_ref)
        self._peaks = (np.zeros(self._n), np.zeros(self._n))
        t0 = time.perf_counter()
        self._simulate((q2, qd2, qdd2))
        self.wall_time += time.perf_counter() - t0
        self._ref = q2[-1].copy()

    def read(self, timeout: float | None = None) -> Measurement:
        """Joint angles and velocities at the end of the last command, sim-time stamped, with
        the peak speed and following error of its ticks."""
        qd_peak, err_peak = self._peaks
        return Measurement(
            self._q.copy(), self.sim_time, self._qd.copy(), qd_peak.copy(), err_peak.copy()
        )

    def planned_peak_speed(self, q_from, q_to) -> np.ndarray:
        """Peak joint speeds, rad/s (n_joints,), of the quintic ``command(q_to)`` would track
        from ``q_from``: 15/8 |dq| / T (T the move's duration)."""
        _, n_move = move_ticks(self, q_from, q_to)
        return peak_speed(q_from, q_to, n_move, self.dt)

    def limit_speed(self, qd_max) -> None:
        """Stretch every later ``command`` in time to stay within ``qd_max`` (rad/s per joint,
        None: no limit) and the torque limits
        (:func:`vqtam.robot.plants.time_scaling.stretched_ticks`)."""
        self._speed_cap = None if qd_max is None else np.asarray(qd_max, dtype=float).copy()

    def reset(self, q) -> None:
        """Place the arm at rest at ``q`` (n_joints,), radians (the reference follows)."""
        self._q = self.validate_setpoint(q, "q")
        self._qd = np.zeros(self._n)
        self._ref = self._q.copy()

    # ------------------------------------------------------------------ internals
    def _simulate(self, ref: tuple[np.ndarray, ...]) -> None:
        q, qd = self._q.copy(), self._qd.copy()
        qd_peak, err_peak = self._peaks
        if self.kernel:
            nominal, arm = self._tables
            move = simulate_move
        else:
            nominal, arm = self._nominal_id, self._arm_id
            move = toolbox_move
        sat, rec = move(nominal, arm, self._kp, self._kd, self.dt,
                        self.controller == "computed_torque", self.torque_limits, q, qd, ref,
                        qd_peak, err_peak, self.record)  # fmt: skip
        self.saturated_steps += sat
        self.n_steps += len(ref[0])
        if not (np.all(np.isfinite(q)) and np.abs(qd).max() < _MAX_SPEED):
            raise FloatingPointError(
                f"the dynamic simulation diverged (joint speed above {_MAX_SPEED:g} rad/s or "
                "non-finite state); lower the gains or dt"
            )
        self._q, self._qd = q, qd
        self.sim_time += len(ref[0]) * self.dt
        if rec is not None:
            self.trace.append(rec)


class DynamicPuma(DynamicArm):
    """The PUMA 560 preset of :class:`DynamicArm` (the paper's robot, the toolbox's
    ``Puma560`` with Corke and Armstrong's dynamics).

    Parameters
    ----------
    payload_kg, mass_error_pct, inertia_error_pct, friction, controller, bandwidth, damping, \
gains, dt, settle_time, move_fraction, q0, payload_position, record
        As for :class:`DynamicArm`.
    torque_limits : "auto", array_like of shape (6,), float or None, default="auto"
        ``"auto"``: the published maxima :data:`~vqtam.robot.plants.mujoco.model.
        PUMA_TORQUE_LIMITS` (Armstrong, Khatib and Burdick 1986); explicit limits, N m; or None,
        no limits (an explicit opt-out, recorded in the log's meta).
    """

    def __init__(self, **params: Any) -> None:
        for name in ("robot", "armature"):  # the preset's own (the PUMA has its rotor inertia)
            if name in params:
                raise TypeError(f"DynamicPuma() got an unexpected keyword argument {name!r}")
        super().__init__("Puma560", **params)

    def __repr__(self) -> str:
        return (
            f"DynamicPuma(payload_kg={self.payload_kg!r}, mass_error_pct={self.mass_error_pct!r}, "
            f"inertia_error_pct={self.inertia_error_pct!r}, friction={self.friction!r}, "
            f"controller={self.controller!r}, settle_time={self.settle_time!r})"
        )


def _preset_signature() -> inspect.Signature:
    """DynamicArm's keyword parameters without ``robot`` and ``armature`` (for ``help``)."""
    arm = inspect.signature(DynamicArm.__init__)
    self_, *rest = arm.parameters.values()
    keep = [p.replace(kind=p.KEYWORD_ONLY) for p in rest if p.name not in ("robot", "armature")]
    return arm.replace(parameters=[self_, *keep])


DynamicPuma.__init__.__signature__ = _preset_signature()  # type: ignore[attr-defined]
