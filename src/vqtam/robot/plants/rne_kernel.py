r"""The toolbox's recursive Newton-Euler as numba code, the same bits: the dynamic plant's
inverse dynamics and inertia inside its compiled move (:mod:`.move_kernel`).

:class:`vqtam.robot.plants.dynamic.DynamicArm` spends a command's thousand ticks calling the
toolbox's C recursive Newton-Euler (``frne``) ``n + 2`` times per tick from Python (the
nominal torque, M(q) row by row, the arm's bias torque), with the overhead of a Python call
each time. :func:`vqtam.robot.plants.move_kernel.simulate_move` does the same arithmetic in
one numba call per move, with the functions of this module:

- :func:`_rne` is the toolbox's ``newton_euler`` (roboticstoolbox-python 1.5,
  ``cpp-extensions/ne.c`` with ``vmath.c``) line for line: standard and modified
  Denavit-Hartenberg, revolute and prismatic joints, the same order of every sum and product,
  then the actuator terms the toolbox adds,

  .. math:: \tau_j \mathrel{+}= G_j^2 J_{m,j} \ddot q_j + G_j^2 B_j \dot q_j
            + |G_j| \big(T_{c,j}^+ [\dot q_j > 0] + T_{c,j}^- [\dot q_j < 0]\big),

  (motor inertia reflected through the gear, viscous and Coulomb friction). One recursion
  serves both conventions (``mdh``): only the outward step of a link (:func:`_forward_mdh`,
  :func:`_forward_std`), the frame the next link's wrench is carried over in and the lever to
  the centre of mass differ; what they share is written once (:func:`_point_acc`,
  :func:`_euler`). Where the C code adds ``a + b`` and this code ``b + a`` the bits are the
  same (IEEE 754 addition commutes);
- the link rotations are ``rot_mat`` of the toolbox's ``frne_nb.cpp`` (libm's ``sin``/``cos``,
  as the C code calls them);
- M(q) is built as the toolbox's ``inertia`` builds it: row i is the torque at unit
  acceleration of joint i without velocity and gravity (the transpose of a column, bit for
  bit the matrix the old path solved);
- :func:`rne` and :func:`inertia` are the same from Python (the oracle tests call them
  against the toolbox's ``rne`` and ``inertia``).

No BLAS, no ``np.dot``, no ``fastmath``: every operation is a scalar IEEE 754 double operation
in a fixed order (as the C code, built without fused multiply-adds), so the kernel gives the
toolbox path's bits on every CPU, compiled or as plain Python (``NUMBA_DISABLE_JIT=1``).
The parameters come from :func:`arm_table`, the 24 numbers per link the toolbox copies to its
C structure (``DHRobot._copy_to_cpp``), so a payload, changed masses, friction and armature
reach the kernel as they reach ``rne``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

__all__ = ["ArmTable", "arm_table", "inertia", "rne"]


class ArmTable(NamedTuple):
    """A DH arm's dynamic parameters as the toolbox's C code holds them.

    Attributes
    ----------
    links : ndarray, shape (n_joints, 24)
        Per link: alpha, a, theta, d, sigma (0 revolute, 1 prismatic), offset, m, r (3),
        I (9, row-major flatten), Jm, G, B, Tc (2). SI units.
    mdh : int
        1 for modified Denavit-Hartenberg, 0 for standard.
    gravity : ndarray, shape (3,)
        The acceleration the base feels, in the base frame: minus (base R)^T times the
        robot's gravity, m/s^2 (the C code's ``robot->gravity``).
    no_gravity : ndarray, shape (3,)
        The same for a zero gravity (as the toolbox's ``inertia`` passes it; signed zeros
        kept).
    """

    links: np.ndarray
    mdh: int
    gravity: np.ndarray
    no_gravity: np.ndarray


def _base_gravity(base_r: np.ndarray, g) -> np.ndarray:
    # frne_nb.cpp: grav_root = R^T g (rot_trans_vect_mult), then negated, in that order
    br = base_r.reshape(9)
    gx, gy, gz = (float(v) for v in g)
    out = np.empty(3)
    out[0] = -(br[0] * gx + br[3] * gy + br[6] * gz)
    out[1] = -(br[1] * gx + br[4] * gy + br[7] * gz)
    out[2] = -(br[2] * gx + br[5] * gy + br[8] * gz)
    return out


def arm_table(robot: Any) -> ArmTable:
    """The kernel's parameters of a toolbox ``DHRobot`` (the numbers its ``rne`` uses).

    Parameters
    ----------
    robot : roboticstoolbox DHRobot
        With dynamic parameters; read, never changed.

    Returns
    -------
    ArmTable
    """
    n = int(robot.n)
    links = np.zeros((n, 24))
    for i, link in enumerate(robot.links):
        row = links[i]
        row[0], row[1], row[2], row[3] = link.alpha, link.a, link.theta, link.d
        row[4], row[5], row[6] = link.sigma, link.offset, link.m
        row[7:10] = np.asarray(link.r, dtype=float).flatten()
        row[10:19] = np.asarray(link.I, dtype=float).flatten()
        row[19], row[20], row[21] = link.Jm, link.G, link.B
        row[22:24] = np.asarray(link.Tc, dtype=float).flatten()
    base_r = np.ascontiguousarray(robot.base.R, dtype=float)
    return ArmTable(
        links,
        int(bool(robot.mdh)),
        _base_gravity(base_r, np.asarray(robot.gravity, dtype=float)),
        _base_gravity(base_r, np.zeros(3)),
    )


# ---------------------------------------------------------------- vmath.c, on 3-tuples
@njit(cache=True, nogil=True)
def _cross(a, b):  # pragma: no cover - compiled
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, nogil=True)
def _add(a, b):  # pragma: no cover - compiled
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, nogil=True)
def _scal(a, s):  # pragma: no cover - compiled
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True, nogil=True)
def _get(A, j):  # pragma: no cover - compiled
    return (A[j, 0], A[j, 1], A[j, 2])


@njit(cache=True, nogil=True)
def _put(A, j, v):  # pragma: no cover - compiled
    A[j, 0], A[j, 1], A[j, 2] = v[0], v[1], v[2]


@njit(cache=True, nogil=True)
def _rot(R, j, v):  # pragma: no cover - compiled
    # rot_vect_mult: R v, R[j] holding the columns n, o, a as rows
    return (
        R[j, 0, 0] * v[0] + R[j, 1, 0] * v[1] + R[j, 2, 0] * v[2],
        R[j, 0, 1] * v[0] + R[j, 1, 1] * v[1] + R[j, 2, 1] * v[2],
        R[j, 0, 2] * v[0] + R[j, 1, 2] * v[1] + R[j, 2, 2] * v[2],
    )


@njit(cache=True, nogil=True)
def _rott(R, j, v):  # pragma: no cover - compiled
    # rot_trans_vect_mult: R^T v
    return (
        R[j, 0, 0] * v[0] + R[j, 0, 1] * v[1] + R[j, 0, 2] * v[2],
        R[j, 1, 0] * v[0] + R[j, 1, 1] * v[1] + R[j, 1, 2] * v[2],
        R[j, 2, 0] * v[0] + R[j, 2, 1] * v[1] + R[j, 2, 2] * v[2],
    )


@njit(cache=True, nogil=True)
def _matv(L, j, v):  # pragma: no cover - compiled
    # mat_vect_mult on the flattened inertia I = L[j, 10:19]
    return (
        L[j, 10] * v[0] + L[j, 13] * v[1] + L[j, 16] * v[2],
        L[j, 11] * v[0] + L[j, 14] * v[1] + L[j, 17] * v[2],
        L[j, 12] * v[0] + L[j, 15] * v[1] + L[j, 18] * v[2],
    )


@njit(cache=True, nogil=True)
def _rotations(L, mdh, q, R, P):  # pragma: no cover - compiled
    """frne_nb.cpp's rot_mat for every link: R (n, 3, 3) columns n, o, a; P (n, 3) r."""
    for j in range(L.shape[0]):
        if L[j, 4] == 0.0:  # revolute
            th, d = q[j] + L[j, 5], L[j, 3]
        else:
            th, d = L[j, 2], q[j] + L[j, 5]
        st, ct = math.sin(th), math.cos(th)
        sa, ca = math.sin(L[j, 0]), math.cos(L[j, 0])
        if mdh == 0:
            R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = ct, st, 0.0
            R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = -ca * st, ca * ct, sa
            R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = sa * st, -sa * ct, ca
            P[j, 0], P[j, 1], P[j, 2] = L[j, 1], d * sa, d * ca
        else:
            R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = ct, st * ca, st * sa
            R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = -st, ca * ct, ct * sa
            R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = 0.0, -sa, ca
            P[j, 0], P[j, 1], P[j, 2] = L[j, 1], -d * sa, d * ca


@njit(cache=True, nogil=True)
def _point_acc(w, wd, p):  # pragma: no cover - compiled
    # the acceleration of a point p of a rotating frame beyond its origin's: wd x p + w x (w x p)
    return _add(_cross(wd, p), _cross(w, _cross(w, p)))


@njit(cache=True, nogil=True)
def _euler(L, j, w, wd):  # pragma: no cover - compiled
    # Euler's equation about the centre of mass: I wd + w x (I w)
    return _add(_matv(L, j, wd), _cross(w, _matv(L, j, w)))


@njit(cache=True, nogil=True)
def _forward_mdh(L, j, R, P, qdv, qddv, g, w, wd, acc):  # pragma: no cover - compiled
    """ne.c's outward step of link j, modified DH: w, wd, acc of link j from link j - 1."""
    pj = _get(P, j)
    if L[j, 4] == 0.0:  # revolute
        if j == 0:
            _put(w, j, qdv)
            _put(wd, j, qddv)
            t1 = g
        else:
            t1 = _rott(R, j, _get(w, j - 1))
            _put(w, j, _add(t1, qdv))
            t3 = _rott(R, j, _get(wd, j - 1))
            _put(wd, j, _add(_add(_cross(t1, qdv), t3), qddv))
            t1 = _add(_point_acc(_get(w, j - 1), _get(wd, j - 1), pj), _get(acc, j - 1))
        _put(acc, j, _rott(R, j, t1))
    elif j == 0:
        _put(w, j, qdv)
        _put(wd, j, qddv)
        _put(acc, j, g)
    else:
        wp = _get(w, j - 1)
        _put(w, j, _rott(R, j, wp))
        _put(wd, j, _rott(R, j, _get(wd, j - 1)))
        t1 = _add(_point_acc(wp, _get(wd, j - 1), pj), _get(acc, j - 1))
        a = _add(_rott(R, j, t1), _scal(_cross(_rott(R, j, wp), qdv), 2.0))
        _put(acc, j, _add(a, qddv))
    return qddv


@njit(cache=True, nogil=True)
def _forward_std(L, j, R, P, qdv, qddv, g, w, wd, acc):  # pragma: no cover - compiled
    """ne.c's outward step of link j, standard DH (returns qddv: a prismatic joint 0 adds
    gravity to it for the next links, as ne.c does)."""
    pj = _get(P, j)
    if L[j, 4] == 0.0:  # revolute
        wj = _rott(R, j, qdv if j == 0 else _add(_get(w, j - 1), qdv))
        _put(w, j, wj)
        if j == 0:
            t3 = qddv
        else:
            t3 = _add(_add(_get(wd, j - 1), qddv), _cross(_get(w, j - 1), qdv))
        wdj = _rott(R, j, t3)
        _put(wd, j, wdj)
        t1 = _rott(R, j, g) if j == 0 else _rott(R, j, _get(acc, j - 1))
        _put(acc, j, _add(_point_acc(wj, wdj, pj), t1))
        return qddv
    if j == 0:
        wj, wdj = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        qddv = _add(qddv, g)  # kept for the next links, as ne.c does
        a = _rott(R, j, qddv)
    else:
        wj = _rott(R, j, _get(w, j - 1))
        wdj = _rott(R, j, _get(wd, j - 1))
        a = _rott(R, j, _add(qddv, _get(acc, j - 1)))
    _put(w, j, wj)
    _put(wd, j, wdj)
    a = _add(a, _cross(wdj, pj))
    a = _add(a, _scal(_cross(wj, _rott(R, j, qdv)), 2.0))
    _put(acc, j, _add(a, _cross(wj, _cross(wj, pj))))
    return qddv


@njit(cache=True, nogil=True)
def _rne(L, mdh, R, P, qd, qdd, grav, tau, W):  # pragma: no cover - compiled
    """ne.c's newton_euler, no external wrench: tau (n,) from qd, qdd (n,) and the rotations.

    One recursion for both conventions (``mdh``): outward, the link's velocities and
    accelerations (:func:`_forward_mdh`, :func:`_forward_std`, the only steps that differ
    beyond the frame the next link's wrench is carried over in); inward, the wrench
    f, n of every link from its centre-of-mass acceleration (abar), Euler's equation and the
    next link's wrench. W (6, n, 3): work space for omega, omega_dot, acc, abar, f, n.
    """
    n = L.shape[0]
    w, wd, acc, abar, f, nn = W[0], W[1], W[2], W[3], W[4], W[5]
    zero = (0.0, 0.0, 0.0)
    g = (grav[0], grav[1], grav[2])
    qdv, qddv = zero, zero
    for j in range(n):
        qdv = (qdv[0], qdv[1], qd[j])
        qddv = (qddv[0], qddv[1], qdd[j])
        if mdh == 1:
            qddv = _forward_mdh(L, j, R, P, qdv, qddv, g, w, wd, acc)
        else:
            qddv = _forward_std(L, j, R, P, qdv, qddv, g, w, wd, acc)
        rbar = (L[j, 7], L[j, 8], L[j, 9])
        _put(abar, j, _add(_point_acc(_get(w, j), _get(wd, j), rbar), _get(acc, j)))

    for j in range(n - 1, -1, -1):
        rbar = (L[j, 7], L[j, 8], L[j, 9])
        pj = _get(P, j)
        F = _scal(_get(abar, j), L[j, 6])
        N = _euler(L, j, _get(w, j), _get(wd, j))
        if j == n - 1:  # the last link: no wrench from beyond
            _put(f, j, _add(F, zero))
            coupling = zero
        else:
            f_next = _get(f, j + 1)
            _put(f, j, _add(F, _rot(R, j + 1, f_next)))
            if mdh == 1:  # the next link's wrench, carried into frame j
                t1 = _rot(R, j + 1, _get(nn, j + 1))
                coupling = _add(t1, _cross(_get(P, j + 1), _rot(R, j + 1, f_next)))
            else:
                t3 = _add(_cross(_rott(R, j + 1, pj), f_next), _get(nn, j + 1))
                coupling = _rot(R, j + 1, t3)
        lever = rbar if mdh == 1 else _add(pj, rbar)  # from the frame's origin to the centre
        _put(nn, j, _add(_add(coupling, _cross(lever, F)), N))

    for j in range(n):
        if mdh == 1:
            z = (0.0, 0.0, 1.0)
        else:
            z = _rott(R, j, (0.0, 0.0, 1.0))
        v = _get(nn, j) if L[j, 4] == 0.0 else _get(f, j)
        t = v[0] * z[0] + v[1] * z[1] + v[2] * z[2]
        G, Jm, B = L[j, 20], L[j, 19], L[j, 21]
        t += G * G * Jm * qdd[j]
        t += G * G * B * qd[j]
        t += abs(G) * ((L[j, 22] if qd[j] > 0 else 0.0) + (L[j, 23] if qd[j] < 0 else 0.0))
        tau[j] = t


@njit(cache=True, nogil=True)
def _inertia(L, mdh, R, P, grav0, M, zq, unit, tau, W):  # pragma: no cover - compiled
    """M (n, n): row i the torque at unit acceleration i, no velocity, gravity grav0."""
    n = L.shape[0]
    for i in range(n):
        for k in range(n):
            unit[k] = 0.0
        unit[i] = 1.0
        _rne(L, mdh, R, P, zq, unit, grav0, tau, W)
        for k in range(n):
            M[i, k] = tau[k]


def _vec(x, n: int) -> np.ndarray:
    # a fresh writable C array: numba compiles read-only arrays as another signature
    return np.array(np.broadcast_to(np.asarray(x, dtype=np.float64), n), order="C")


def rne(table: ArmTable, q, qd, qdd, gravity: bool = True) -> np.ndarray:
    """Joint torques, N m (n_joints,), of the arm at (q, qd, qdd): the toolbox's ``rne``.

    Parameters
    ----------
    table : ArmTable
        From :func:`arm_table`.
    q, qd, qdd : array_like, shape (n_joints,)
        Joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
    gravity : bool, default=True
        Include the robot's gravity (False: as ``inertia`` calls it).
    """
    n = table.links.shape[0]
    R, P, W = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((6, n, 3))
    tau = np.empty(n)
    _rotations(table.links, table.mdh, _vec(q, n), R, P)
    g = table.gravity if gravity else table.no_gravity
    _rne(table.links, table.mdh, R, P, _vec(qd, n), _vec(qdd, n), g, tau, W)
    return tau


def inertia(table: ArmTable, q) -> np.ndarray:
    """The joint-space inertia M(q), kg m^2 (n_joints, n_joints), as the toolbox's
    ``inertia`` builds it (row i: the torques at unit acceleration of joint i)."""
    n = table.links.shape[0]
    R, P, W = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((6, n, 3))
    M = np.empty((n, n))
    _rotations(table.links, table.mdh, _vec(q, n), R, P)
    _inertia(table.links, table.mdh, R, P, table.no_gravity, M, np.zeros(n), np.empty(n),
             np.empty(n), W)  # fmt: skip
    return M
