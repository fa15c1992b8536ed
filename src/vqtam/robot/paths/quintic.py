r"""The toolbox's quintic (``jtraj``) and multi-segment (``mstraj``) joint trajectories, summed
in a fixed order so that every machine gives the same bits.

The toolbox evaluates its quintic as a matrix product, ``tt @ coeffs`` with ``tt`` the
(n_samples, 6) powers of the normalised time: numpy hands that to BLAS, and which OpenBLAS
kernel runs (Haswell with fused multiply-adds, Sandybridge, an SSE-only one, ...) depends on the
CPU, each with its own summation order. The difference is in the last bit, but the robot loop
feeds it back for hundreds of steps and the study's numbers moved (issue 20). Here the same
polynomial is evaluated by elementwise operations in one written-out order (Horner's scheme),
which numpy performs the same way on every CPU:

.. math:: q(s) = ((((A s + B) s + C) s + 0) s + E) s + F, \quad s = t / T,

with the toolbox's coefficients (Corke, *Robotics, Vision and Control*, 3rd ed., sec. 3.3.1)

.. math:: A = 6 \Delta - 3 (\dot q_1 + \dot q_0) T, \quad
          B = -15 \Delta + (8 \dot q_0 + 7 \dot q_1) T, \quad
          C = 10 \Delta - (6 \dot q_0 + 4 \dot q_1) T, \quad E = \dot q_0 T, \quad F = q_0,

:math:`\Delta = q_1 - q_0`. The tests check both functions against the toolbox's to 1e-12
(radians; rad/s and rad/s^2 relative to the path's scale).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["JointTrajectory", "jtraj", "mstraj"]


class JointTrajectory(NamedTuple):
    """Samples of a joint trajectory: positions (rad), velocities (rad/s), accelerations
    (rad/s^2), each of shape (n_samples, n_joints), at the times ``t`` (s), shape (n_samples,)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def jtraj(q0, qf, t, qd0=None, qd1=None) -> JointTrajectory:
    """A quintic from ``q0`` to ``qf``: the toolbox's ``jtraj`` in a fixed summation order.

    Parameters
    ----------
    q0, qf : array_like, shape (n_joints,)
        Start and end joints, radians.
    t : int or array_like, shape (n_samples,)
        Number of samples over unit time, or the sample times in seconds; as in the toolbox,
        the motion lasts ``max(t)`` seconds and the times are ``t / max(t)`` of it.
    qd0, qd1 : array_like, shape (n_joints,), optional
        Start and end velocities, rad/s; default zero.

    Returns
    -------
    JointTrajectory
        ``q``, ``qd``, ``qdd`` of shape (n_samples, n_joints).
    """
    if isinstance(t, (int, np.integer)):
        ts = np.linspace(0.0, 1.0, int(t))
        tv, tscal = ts * int(t), 1.0
    else:
        tv = np.asarray(t, dtype=float).ravel()
        tscal = float(np.max(tv))
        ts = tv / tscal
    q0 = np.asarray(q0, dtype=float).ravel()
    qf = np.asarray(qf, dtype=float).ravel()
    if q0.shape != qf.shape:
        raise ValueError(f"q0 and qf must have the same length, got {q0.size} and {qf.size}")
    v0 = np.zeros_like(q0) if qd0 is None else np.asarray(qd0, dtype=float).ravel()
    v1 = np.zeros_like(q0) if qd1 is None else np.asarray(qd1, dtype=float).ravel()
    if v0.shape != q0.shape or v1.shape != q0.shape:
        raise ValueError(
            f"qd0 and qd1 must have {q0.size} entries like q0, got {v0.size} and {v1.size}"
        )
    d = qf - q0
    A = 6.0 * d - 3.0 * (v1 + v0) * tscal
    B = -15.0 * d + (8.0 * v0 + 7.0 * v1) * tscal
    C = 10.0 * d - (6.0 * v0 + 4.0 * v1) * tscal
    E = v0 * tscal
    s = ts[:, None]
    # Horner's scheme, written out: each line one elementwise multiply or add (no BLAS)
    q = ((((A * s + B) * s + C) * s) * s + E) * s + q0
    qd = ((((5.0 * A) * s + 4.0 * B) * s + 3.0 * C) * s * s + E) / tscal
    qdd = (((20.0 * A) * s + 12.0 * B) * s + 6.0 * C) * s / tscal**2
    return JointTrajectory(tv, q, qd, qdd)


def _mrange(start: float, stop: float, step: float) -> np.ndarray:
    """MATLAB's start:step:stop as the toolbox's mstraj builds it (the end included)."""
    return np.arange(round(start / step), round(stop / step) + 1) * step


def mstraj(viapoints, dt: float, tacc: float, tsegment, q0) -> JointTrajectory:
    """A multi-segment trajectory through via points with quintic blends: the toolbox's
    ``mstraj`` (segment times given, start and end at rest) with :func:`jtraj` as its blend.

    Parameters
    ----------
    viapoints : array_like, shape (n_segments, n_joints)
        The points to pass near, radians (the start ``q0`` not included).
    dt : float
        Sample time, seconds.
    tacc : float
        Blend time at every via point, seconds (rounded up to a multiple of ``dt``).
    tsegment : array_like, shape (n_segments,)
        Time of each segment, seconds.
    q0 : array_like, shape (n_joints,)
        Start joints, radians.

    Returns
    -------
    JointTrajectory
        Samples every ``dt`` seconds from the first step after ``q0``.
    """
    via = np.atleast_2d(np.asarray(viapoints, dtype=float))
    ns, nj = via.shape
    tseg_all = np.asarray(tsegment, dtype=float).ravel()
    if tseg_all.size != ns:
        raise ValueError(f"tsegment must have {ns} entries (one per via point), got {tseg_all}")
    q_prev = np.asarray(q0, dtype=float).ravel()
    qa = q_prev.copy()
    qd_prev = np.zeros(nj)
    qs, qds, qdds = [], [], []
    tacc_seg = math.ceil(tacc / dt) * dt
    tacc2 = math.ceil(tacc_seg / 2 / dt) * dt
    q_next = q_prev
    for seg in range(ns):
        q_next = via[seg]
        taccx = tacc2 if seg == 0 else tacc_seg
        tseg = float(tseg_all[seg])
        qd = (q_next - q_prev) / tseg
        if taccx > 0:
            blend = jtraj(qa, q_prev + tacc2 * qd, _mrange(0, taccx, dt), qd0=qd_prev, qd1=qd)
            qs.append(blend.q[1:])
            qds.append(blend.qd[1:])
            qdds.append(blend.qdd[1:])
        for tk in _mrange(tacc2 + dt, tseg - tacc2, dt):
            s = tk / tseg
            qa = (1 - s) * q_prev + s * q_next
            qs.append(qa[None, :])
            qds.append(qd[None, :])
            qdds.append(np.zeros((1, nj)))
        q_prev, qd_prev = q_next, qd
    if tacc2 > 0:
        blend = jtraj(qa, q_next, _mrange(0, tacc2, dt), qd0=qd_prev, qd1=np.zeros(nj))
        qs.append(blend.q[1:])
        qds.append(blend.qd[1:])
        qdds.append(blend.qdd[1:])
    q = np.vstack(qs)
    return JointTrajectory(dt * np.arange(len(q)), q, np.vstack(qds), np.vstack(qdds))
