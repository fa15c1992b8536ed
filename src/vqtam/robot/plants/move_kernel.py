"""The dynamic plant's move in one compiled call: controller, inverse dynamics, solve and
semi-implicit Euler, tick by tick at 1 kHz, the same bits as the tick-by-tick Python path.

:func:`simulate_move` is :class:`vqtam.robot.plants.dynamic.DynamicArm`'s move (its
``_simulate``), the old Python loop (:func:`vqtam.robot.plants.rigid_body.toolbox_move`)
element by element in numpy's order: the controller's torque from the nominal model (computed
torque or PD + gravity), the clip at the torque limits with the clipped ticks counted, the
arm's bias torque and M(q) from :mod:`vqtam.robot.plants.rne_kernel` (the toolbox's C
Newton-Euler ported line by line), :func:`vqtam.robot.plants.small_solve._solve`, the Euler
step, the running peaks of speed and following error and the recorded trace. No BLAS, no
``fastmath``: the same bits on every CPU, compiled or as plain Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .rne_kernel import ArmTable, _inertia, _rne, _rotations, _vec
from .small_solve import _solve

__all__ = ["simulate_move"]

#: Status codes of :func:`_move`.
OK, SINGULAR = 0, 1


@njit(cache=True, nogil=True)
def _move(nom, arm, mdh_nom, mdh_arm, g_nom, g_arm, g0_arm, kp, kd, dt, ct, lim, has_lim,
          q, qd, qr, qdr, qddr, qd_peak, err_peak, rec, record):  # fmt: skip  # pragma: no cover
    n = q.shape[0]
    Rn, Pn = np.empty((n, 3, 3)), np.empty((n, 3))
    Ra, Pa = np.empty((n, 3, 3)), np.empty((n, 3))
    W = np.empty((6, n, 3))
    M = np.empty((n, n))
    tau, h, b, acc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    zq, unit, tmp = np.zeros(n), np.empty(n), np.empty(n)
    sat = 0
    for k in range(qr.shape[0]):
        _rotations(nom, mdh_nom, q, Rn, Pn)
        if ct:  # qddr + kd * ed + kp * e, numpy's order
            for j in range(n):
                acc[j] = qddr[k, j] + kd[j] * (qdr[k, j] - qd[j]) + kp[j] * (qr[k, j] - q[j])
            _rne(nom, mdh_nom, Rn, Pn, qd, acc, g_nom, tau, W)
        else:  # kp * e + kd * ed + g0
            _rne(nom, mdh_nom, Rn, Pn, zq, zq, g_nom, tmp, W)
            for j in range(n):
                tau[j] = kp[j] * (qr[k, j] - q[j]) + kd[j] * (qdr[k, j] - qd[j]) + tmp[j]
        if has_lim:
            over = False
            for j in range(n):
                if abs(tau[j]) > lim[j]:
                    over = True
            if over:
                sat += 1
                for j in range(n):  # np.clip(tau, -lim, lim)
                    tau[j] = min(max(tau[j], -lim[j]), lim[j])
        _rotations(arm, mdh_arm, q, Ra, Pa)
        _rne(arm, mdh_arm, Ra, Pa, qd, zq, g_arm, h, W)
        _inertia(arm, mdh_arm, Ra, Pa, g0_arm, M, zq, unit, tmp, W)
        for j in range(n):
            b[j] = tau[j] - h[j]
        x, ok = _solve(M, b)
        if not ok:
            return sat, k, SINGULAR
        for j in range(n):
            qd[j] = qd[j] + dt * x[j]
        for j in range(n):
            q[j] = q[j] + dt * qd[j]
        for j in range(n):  # np.maximum: a NaN stays
            v = abs(qd[j])
            if not (qd_peak[j] >= v) and not math.isnan(qd_peak[j]):
                qd_peak[j] = v
            v = abs(qr[k, j] - q[j])
            if not (err_peak[j] >= v) and not math.isnan(err_peak[j]):
                err_peak[j] = v
        if record:
            for j in range(n):
                rec[k, j] = q[j]
    return sat, qr.shape[0], OK


def simulate_move(
    nominal: ArmTable,
    arm: ArmTable,
    kp: np.ndarray,
    kd: np.ndarray,
    dt: float,
    computed_torque: bool,
    torque_limits: np.ndarray | None,
    q: np.ndarray,
    qd: np.ndarray,
    ref: tuple[np.ndarray, np.ndarray, np.ndarray],
    qd_peak: np.ndarray,
    err_peak: np.ndarray,
    record: bool,
) -> tuple[int, np.ndarray | None]:
    """Run the dynamic plant through one reference, tick by tick (``DynamicArm._simulate``).

    Each tick: the controller's torque from the ``nominal`` model (computed torque
    M0 (qdd_r + kd e_d + kp e) + C0 qd + g0, or PD + gravity kp e + kd e_d + g0), clipped at
    ``torque_limits`` (a clipped tick counted), the ``arm``'s acceleration
    M(q)^-1 (tau - h(q, qd)) and a semi-implicit Euler step of ``dt``.

    Parameters
    ----------
    nominal, arm : ArmTable
        The controller's model and the simulated arm (:func:`arm_table`).
    kp, kd : ndarray, shape (n_joints,)
        The controller's gains.
    dt : float
        Step, seconds.
    computed_torque : bool
        Computed torque (True) or PD + gravity.
    torque_limits : ndarray, shape (n_joints,), or None
        N m.
    q, qd : ndarray, shape (n_joints,)
        The state at the start, rad and rad/s; updated in place to the state at the end.
    ref : (q_r, qd_r, qdd_r), each ndarray of shape (n_ticks, n_joints)
        The reference, one row per tick.
    qd_peak, err_peak : ndarray, shape (n_joints,)
        Running maxima of |qd| and |q_r - q| over the ticks, updated in place.
    record : bool
        Return the joint angles of every tick.

    Returns
    -------
    saturated : int
        Ticks with a clipped torque.
    trace : ndarray, shape (n_ticks, n_joints), or None
        With ``record``.

    Raises
    ------
    numpy.linalg.LinAlgError
        M(q) singular at some tick (as :func:`vqtam.robot.plants.small_solve.solve_small`).
    """
    qr, qdr, qddr = (np.array(a, dtype=np.float64, order="C") for a in ref)  # writable
    n = q.shape[0]
    rec = np.empty((qr.shape[0] if record else 0, n))
    has_lim = torque_limits is not None
    lim = _vec(torque_limits if has_lim else 0.0, n)
    sat, k, status = _move(
        nominal.links, arm.links, nominal.mdh, arm.mdh, nominal.gravity, arm.gravity,
        arm.no_gravity, _vec(kp, n), _vec(kd, n), float(dt), bool(computed_torque), lim,
        has_lim, q, qd, qr, qdr, qddr, qd_peak, err_peak, rec, bool(record),
    )  # fmt: skip
    if status == SINGULAR:
        raise np.linalg.LinAlgError(
            f"simulate_move: the arm's {n} x {n} inertia matrix is singular at tick {k}"
        )
    return int(sat), (rec if record else None)
