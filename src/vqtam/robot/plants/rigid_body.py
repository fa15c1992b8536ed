"""The arm the dynamic plant simulates: a toolbox model with parametric changes, and its
recursive Newton-Euler called without the public methods' per-call checks.

:func:`perturbed_arm` copies an arm (by name or model) and changes it as the real arm differs
from the controller's model: a payload at the tool, link masses and inertias off by a
percentage, friction kept or removed, rotor inertia ("armature") for joints the model leaves
without any. :class:`_InverseDynamics` is what :func:`toolbox_move`, the Python path of
:class:`vqtam.robot.DynamicArm`, calls ``n + 2`` times per 1 kHz step (the compiled path,
:mod:`vqtam.robot.plants.rne_kernel`, gives the same bits in one call per move).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .arms import resolve_arm
from .small_solve import solve_small

__all__ = ["dynamic_models", "perturbed_arm", "perturbed_puma560", "toolbox_move"]


def _fresh(robot: Any) -> Any:
    """A modifiable copy of an arm given by name or as a model."""
    if isinstance(robot, str):
        return resolve_arm(robot, copy=True)
    import copy

    model = resolve_arm(robot)
    fresh = copy.deepcopy(model)
    tag = getattr(model, "_vqtam_arm", None)
    if tag:
        fresh._vqtam_arm = tag
    return fresh


def _add_armature(robot: Any, armature: float) -> Any:
    """Give every joint without rotor inertia (Jm G^2 = 0) ``armature`` kg m^2 of it."""
    if armature:
        for link in robot.links:
            if link.Jm * link.G**2 == 0.0:
                link.G = 1.0 if link.G == 0 else link.G
                link.Jm = armature / link.G**2
    return robot


def perturbed_arm(
    robot: Any = "Puma560",
    payload_kg: float = 0.0,
    mass_error_pct: float = 0.0,
    inertia_error_pct: float = 0.0,
    friction: bool = False,
    payload_position=(0.0, 0.0, 0.0),
    armature: float = 0.0,
) -> Any:
    """A toolbox arm with parametric changes (a fresh copy; the model given is not changed).

    Parameters
    ----------
    robot : str or roboticstoolbox DHRobot, default="Puma560"
        A name of :func:`vqtam.robot.plants.arms.resolve_arm` or a model with dynamic parameters.
    payload_kg : float
        Point mass added at ``payload_position`` in the end-effector frame (toolbox
        ``payload``), kg.
    mass_error_pct, inertia_error_pct : float
        Every link's mass / inertia tensor scaled by (1 + pct / 100).
    friction : bool
        Keep the model's viscous and Coulomb joint friction (False removes both).
    payload_position : array_like, shape (3,)
        Metres, end-effector frame.
    armature : float, default=0
        Rotor inertia, kg m^2, given to every joint the model leaves without one.

    Returns
    -------
    roboticstoolbox DHRobot
    """
    robot = _add_armature(_fresh(robot), armature)
    tag = getattr(robot, "_vqtam_arm", None)
    fm = 1.0 + mass_error_pct / 100.0
    fi = 1.0 + inertia_error_pct / 100.0
    for link in robot.links:
        link.m = link.m * fm
        link.I = np.asarray(link.I) * fi
    if payload_kg:
        robot.payload(payload_kg, np.asarray(payload_position, dtype=float))
    if not friction:
        # after the payload: nofriction() copies the links but leaves the copy's ee_links
        # pointing at the original ones, where payload() would then add the mass unseen
        robot = robot.nofriction(coulomb=True, viscous=True)
    robot.delete_rne()  # the C copy of the parameters is rebuilt on the next rne call
    if tag:
        robot._vqtam_arm = tag
    robot.name = f"perturbed {tag or robot.name}"
    return robot


def perturbed_puma560(
    payload_kg: float = 0.0,
    mass_error_pct: float = 0.0,
    inertia_error_pct: float = 0.0,
    friction: bool = False,
    payload_position=(0.0, 0.0, 0.0),
) -> Any:
    """A toolbox PUMA 560 with parametric changes (:func:`perturbed_arm` of ``"Puma560"``)."""
    return perturbed_arm(
        "Puma560", payload_kg, mass_error_pct, inertia_error_pct, friction, payload_position
    )


class _InverseDynamics:
    """The toolbox's recursive Newton-Euler (its C ``frne``) for one robot, without the
    argument checks the public ``rne`` repeats on every call (about 5x faster per call).

    The result is checked against the public ``robot.rne`` / ``robot.inertia`` at a random
    state when built; if that check fails, or the toolbox's internals differ, the public
    methods are used.
    """

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        n = self.n = int(robot.n)
        self._rows = np.empty((n, n))
        self._z66 = np.zeros((n, n))
        self._eye6 = np.eye(n)
        self._zero3 = np.zeros(3)
        self._fext = np.zeros(6)  # a wrench at the tool
        self._fast = False
        robot.rne(np.zeros(n), np.zeros(n), np.zeros(n))  # builds the C copy of the links
        try:
            from roboticstoolbox.robot.frne import frne

            self._frne = frne
            self._ptr = robot._frne
            self._grav = np.ascontiguousarray(robot.gravity, dtype=float)
            self._base = np.ascontiguousarray(robot.base.R, dtype=float)
            rng = np.random.default_rng(0)
            q, qd, qdd = rng.uniform(-1, 1, (3, n))
            self._fast = True
            ok = np.allclose(self.tau(q, qd, qdd), robot.rne(q, qd, qdd), rtol=0, atol=1e-9)
            ok &= np.allclose(self.inertia(q), robot.inertia(q), rtol=0, atol=1e-9)
            self._fast = bool(ok)
        except (ImportError, AttributeError, TypeError, ValueError):
            self._fast = False

    def tau(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques for (q, qd, qdd) with gravity (rne), shape (n,)."""
        if not self._fast:
            return self.robot.rne(q, qd, qdd)
        tau, _ = self._frne(
            self._ptr, q[None, :], qd[None, :], qdd[None, :], self._grav, self._base, self._fext
        )
        return np.asarray(tau)

    def inertia(self, q: np.ndarray) -> np.ndarray:
        """M(q), shape (n, n): rne at unit accelerations, no velocity, no gravity."""
        if not self._fast:
            return self.robot.inertia(q)
        self._rows[:] = q
        tau, _ = self._frne(
            self._ptr, self._rows, self._z66, self._eye6, self._zero3, self._base, self._fext
        )
        return np.asarray(tau).reshape(self.n, self.n)


_MODELS: dict = {}  # (thread, arm name, parameters) -> the built models: dynamic_models
_MODELS_MAX = 64


def _build_models(robot: Any, armature, payload_kg, mass_pct, inertia_pct, friction, position):
    from .arms import arm_name
    from .rne_kernel import arm_table

    nominal = _add_armature(_fresh(robot), armature).nofriction(coulomb=True, viscous=True)
    nominal.name = f"nominal {arm_name(resolve_arm(robot))}"
    arm = perturbed_arm(robot, payload_kg, mass_pct, inertia_pct, friction, position, armature)
    ids = (_InverseDynamics(nominal), _InverseDynamics(arm))
    return nominal, arm, ids, (arm_table(nominal), arm_table(arm))


def dynamic_models(
    robot: Any,
    armature: float,
    payload_kg: float,
    mass_error_pct: float,
    inertia_error_pct: float,
    friction: bool,
    payload_position,
) -> tuple:
    """The dynamic plant's controller model and changed arm, once per thread and setting.

    Building them (the toolbox's deep copies of the links, ``nofriction``, the C copies and
    their checks) costs about 20 times a 300-tick move; the study builds the same few arms
    thousands of times. For a named arm the models are kept (at most 64 settings, per thread:
    the toolbox's C ``rne`` writes into its model, so threads never share one); a model given
    as an object is built afresh, as before.

    Parameters
    ----------
    robot : str or roboticstoolbox DHRobot
    armature, payload_kg, mass_error_pct, inertia_error_pct, friction, payload_position
        As for :func:`perturbed_arm` (the nominal model gets only the armature, no friction).

    Returns
    -------
    nominal, arm : roboticstoolbox DHRobot
        Shared: read them, never change them (:class:`vqtam.robot.DynamicArm` hands out
        copies).
    ids : (_InverseDynamics, _InverseDynamics)
        Their fast ``rne`` calls.
    tables : (ArmTable, ArmTable)
        Their parameters for :mod:`vqtam.robot.plants.rne_kernel`.
    """
    import threading

    position = tuple(float(v) for v in np.asarray(payload_position, dtype=float).ravel())
    args = (float(armature), float(payload_kg), float(mass_error_pct),
            float(inertia_error_pct), bool(friction), position)  # fmt: skip
    if not isinstance(robot, str):
        return _build_models(robot, *args)
    key = (threading.get_ident(), robot.lower(), args)
    hit = _MODELS.get(key)
    if hit is None:
        if len(_MODELS) >= _MODELS_MAX:
            _MODELS.pop(next(iter(_MODELS)))
        hit = _MODELS[key] = _build_models(robot, *args)
    return hit


def toolbox_move(nominal, arm, kp, kd, dt, computed_torque, torque_limits, q, qd, ref, qd_peak,
                 err_peak, record) -> tuple[int, np.ndarray | None]:  # fmt: skip
    """One move of the dynamic plant tick by tick through the toolbox's C ``rne``.

    The Python twin of :func:`vqtam.robot.plants.move_kernel.simulate_move` (same parameters,
    same results bit for bit, ``nominal`` and ``arm`` being :class:`_InverseDynamics` here):
    ``n + 2`` toolbox calls per tick (the controller's torque, M(q) row by row, the arm's bias
    torque) and :func:`vqtam.robot.plants.small_solve.solve_small`.
    """
    qr, qdr, qddr = ref
    n = len(q)
    zeros = np.zeros(n)
    rec = np.empty((len(qr), n)) if record else None
    lim = torque_limits
    sat = 0
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(len(qr)):
            e = qr[k] - q
            ed = qdr[k] - qd
            if computed_torque:
                tau = nominal.tau(q, qd, qddr[k] + kd * ed + kp * e)
            else:
                tau = kp * e + kd * ed + nominal.tau(q, zeros, zeros)
            if lim is not None and np.any(np.abs(tau) > lim):
                sat += 1
                tau = np.clip(tau, -lim, lim)
            qdd = solve_small(arm.inertia(q), tau - arm.tau(q, qd, zeros))
            qd += dt * qdd
            q += dt * qd
            np.maximum(qd_peak, np.abs(qd), out=qd_peak)
            np.maximum(err_peak, np.abs(qr[k] - q), out=err_peak)
            if rec is not None:
                rec[k] = q
    return sat, rec
