"""Compiled hot loops (numba) of the SOM: online training, winner search, batch accumulation.

Every kernel has a plain-numpy twin in :mod:`vqtam.som.reference`; the tests check that both
give the same winners and the same weights (float64, 1e-10), and they run the kernels once more
as plain Python with ``NUMBA_DISABLE_JIT=1``.

The winner search lives in :mod:`vqtam.som.winner_kernels` and the distance and argmin both
share in :mod:`vqtam.som.kernel_primitives`; this module keeps the training kernels and
re-exports the search under its old names.

Layout: the kernels take the weights transposed, ``WT`` of shape (n_features, n_neurons), so that
the innermost loops run over neurons in contiguous memory and vectorise.

Winner search (eq. 6) uses a weighted squared distance over the *active* features only:
``sum_a m_a (x_{k_a} - w_{k_a, i})^2`` with ``k_a = active[a]`` and ``m_a = mask_w[a]``, summed
in the order of ``active``; for VQTAM the active features are the input part x_in and every
weight is 1. Ties go to the lowest neuron index.

Speed notes (measured, see ``docs/performance.md``): loops whose bounds numba cannot prove
non-negative are written with unsigned indices, otherwise every access carries a wrap-around
branch and nothing vectorises; no array views are made inside the time loop (each costs atomic
reference counting); the neighbourhood is written out in the time loop; the Gaussian
neighbourhood uses a vectorisable exp (:func:`exp_nonpositive`, within 1 ulp of glibc's and
identical to it for 98 % of arguments) instead of 50 scalar libm calls per iteration. No kernel
uses ``fastmath``, not even its ``"contract"`` flag (fused multiply-adds): whether LLVM may fuse
depends on the CPU numba compiles for, so with it a CPU without FMA would train another map
(issue 20). Compiled on any CPU and as plain Python, every kernel gives the same bits.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kernel_primitives import _argmin_keys, _sq_dist
from .winner_kernels import (
    FEW_ROWS,
    winner_one,
    winner_sq_dist,
    winners_direct,
    winners_few,
    winners_rows,
)

__all__ = [
    "BUBBLE",
    "FEW_ROWS",
    "GAUSSIAN",
    "batch_accumulate",
    "exp_nonpositive",
    "online_train",
    "winner_one",
    "winner_sq_dist",
    "winners_direct",
    "winners_few",
    "winners_rows",
]

GAUSSIAN = 0
BUBBLE = 1

# ---------------------------------------------------------------------------------------------
# exp(x) for x <= 0, vectorisable.
#
# x = k ln2 + r with k = rint(x / ln2) and |r| <= ln2 / 2; k ln2_hi is exact (ln2_hi has 21
# trailing zero bits), so r_hi = x - k ln2_hi is exact and r = r_hi + r_lo with r_lo = -k ln2_lo
# carries the rest (fdlibm's split of ln 2). exp(r) = 1 + r + r^2 q(r) with q the Taylor
# polynomial of degree 11 (truncation < 2e-18 relative), and 1 + r_hi is summed with its exact
# rounding error, so that the result before scaling is within about 0.55 ulp. The scaling by
# 2^k is done in two exact power-of-two multiplications built from the exponent bits (the second
# one rounds once when the result is subnormal). Measured against glibc's exp on 2e6 arguments in
# [-746, 0]: bit-identical for 98.5 %, 1 ulp apart otherwise (numpy's own exp agrees with glibc
# on 95 %). exp(x) = 0 for x < -746, like every correctly rounded exp.
_INV_LN2 = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
(_Q0, _Q1, _Q2, _Q3, _Q4, _Q5, _Q6, _Q7, _Q8, _Q9, _Q10, _Q11) = tuple(
    1.0 / math.factorial(j) for j in range(2, 14)
)


@njit(cache=True, nogil=True)  # no fastmath: the same bits on every CPU
def _scaled_exp_into(D, row, c, eta, out, b1, b2, f1, f2):  # pragma: no cover - compiled
    """out[i] = eta exp(D[row, i] c) for D[row, i] c <= 0 (the Gaussian h of eq. 2 times eta).

    ``b1``, ``b2`` are int64 scratch of len(out) and ``f1``, ``f2`` their float64 views.
    """
    n = out.shape[0]
    for i in range(n):
        xi = max(D[row, i] * c, -746.0)
        k = np.rint(xi * _INV_LN2)
        r_hi = xi - k * _LN2_HI
        r_lo = -k * _LN2_LO
        r = r_hi + r_lo
        q = _Q11
        q = q * r + _Q10
        q = q * r + _Q9
        q = q * r + _Q8
        q = q * r + _Q7
        q = q * r + _Q6
        q = q * r + _Q5
        q = q * r + _Q4
        q = q * r + _Q3
        q = q * r + _Q2
        q = q * r + _Q1
        q = q * r + _Q0
        s = 1.0 + r_hi
        err = (1.0 - s) + r_hi
        out[i] = s + (err + (r_lo + r * r * q))
        ki = np.int64(k)
        ka = ki >> 1
        b1[i] = (ka + 1023) << 52
        b2[i] = (ki - ka + 1023) << 52
    for i in range(n):
        out[i] = eta * ((out[i] * f1[i]) * f2[i])


def exp_nonpositive(x: np.ndarray) -> np.ndarray:
    """exp(x) for x <= 0 with the compiled kernel of the Gaussian neighbourhood (1 ulp).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Arguments <= 0 (larger values are not supported).

    Returns
    -------
    ndarray, shape (n,)
    """
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(1, -1)
    out = np.empty(x.shape[1])
    b1 = np.empty(x.shape[1], dtype=np.int64)
    b2 = np.empty(x.shape[1], dtype=np.int64)
    _scaled_exp_into(x, 0, 1.0, 1.0, out, b1, b2, b1.view(np.float64), b2.view(np.float64))
    return out


# ---------------------------------------------------------------------------------------------
# Online training, eqs. 6-8.


@njit(cache=True, nogil=True)
def _move(WT, X, j, h, lo, hi):  # pragma: no cover - compiled
    """WT[k, i] += h[i] (X[j, k] - WT[k, i]) for every feature k and lo <= i < hi (eqs. 7-8).

    Neurons outside [lo, hi) have h = 0 and would not move. Unsigned indices let numba drop
    the wrap-around test and vectorise; two features share each load of h.
    """
    d = WT.shape[0]
    ulo = np.uint64(lo)
    uhi = np.uint64(hi)
    k = 0
    while k + 2 <= d:
        x0 = X[j, k]
        x1 = X[j, k + 1]
        for i in range(ulo, uhi):
            g = h[i]
            WT[k, i] += g * (x0 - WT[k, i])
            WT[k + 1, i] += g * (x1 - WT[k + 1, i])
        k += 2
    if k < d:
        xk = X[j, k]
        for i in range(ulo, uhi):
            WT[k, i] += h[i] * (xk - WT[k, i])


def online_train(WT, X, order, eta, sigma, lat_sq, active, mask_w, code) -> None:
    """Online SOM / VQTAM training, eqs. 6-8, in place.

    Parameters
    ----------
    WT : ndarray, shape (n_features, n_neurons)
        Weights w_i = [w_i^in, w_i^out] transposed; updated in place.
    X : ndarray, shape (n_samples, n_features)
        Training vectors x(t) = [x_in(t), x_out(t)] (eq. 5).
    order : ndarray of int64, shape (T,)
        Index of the training vector presented at each iteration t.
    eta, sigma : ndarray, shape (T,)
        eta(t) and sigma(t) (lattice units) for each iteration.
    lat_sq : ndarray, shape (n_neurons, n_neurons)
        Squared lattice distances ||r_i - r_j||^2.
    active : ndarray of int64, shape (n_active,)
        Features that drive the winner search (eq. 6: the input part).
    mask_w : ndarray, shape (n_active,)
        Weight of each active feature in the squared distance.
    code : int
        0 Gaussian, 1 bubble.

    The scratch arrays are made here, in NumPy, and passed to the compiled loop
    (:func:`_online_train`): allocations and views inside a kernel each compile an
    implementation of their own on a cold cache (0.1-0.2 s of CPU each).
    """
    n = WT.shape[1]
    dist = np.empty(n)
    b1 = np.empty(n, dtype=np.int64)
    b2 = np.empty(n, dtype=np.int64)
    _online_train(
        WT, X, order, eta, sigma, lat_sq, active, mask_w, int(code), dist,
        dist.view(np.int64), np.empty(n), b1, b2, b1.view(np.float64), b2.view(np.float64),
    )  # fmt: skip


@njit(cache=True, nogil=True)
def _online_train(  # pragma: no cover - compiled
    WT, X, order, eta, sigma, lat_sq, active, mask_w, code, dist, dist_bits, h, b1, b2, f1, f2
):
    """The loop of :func:`online_train`; ``dist_bits`` is ``dist`` viewed as int64 (the
    distances are sums of m (x - w)^2 >= +0), ``f1``, ``f2`` are ``b1``, ``b2`` as float64."""
    n = WT.shape[1]
    for t in range(order.shape[0]):
        j = order[t]
        _sq_dist(WT, X, j, active, mask_w, dist)  # eq. 6: winner on the input part only
        win = _argmin_keys(dist_bits)
        # h[i] = eta(t) h(win, i; t) (eq. 2), written out here rather than in a helper: numba
        # does not inline a helper returning (lo, hi), and the call costs 15 % of an iteration.
        # Gaussian: eta exp(d^2 c), c = -1 / (2 sigma^2). For 2 sigma^2 <= 1e-300 (sigma = 0
        # or so small that c would overflow) every neuron at lattice distance >= 1 would get
        # exp(-1e300) = 0, so only the winner moves, as for the bubble at sigma = 0. Bubble:
        # eta inside the radius (d^2 <= sigma^2), 0 outside; the winner (d = 0) is always in.
        e = eta[t]
        s = sigma[t]
        two_s2 = 2.0 * s * s
        if code == GAUSSIAN and two_s2 > 1e-300:
            _scaled_exp_into(lat_sq, win, -1.0 / two_s2, e, h, b1, b2, f1, f2)
        else:
            s2 = s * s if code == BUBBLE else -1.0
            for i in range(n):
                d2 = lat_sq[win, i]
                h[i] = e if (d2 <= s2) | (d2 == 0.0) else 0.0
        # first and one-past-last neuron with h != 0: the others do not move
        lo = n
        hi = n - n  # an int64, not the literal 0 (which would compile _move once more)
        for i in range(n):
            nz = h[i] != 0.0
            lo = min(lo, i if nz else n)
            hi = max(hi, i + 1 if nz else 0)
        _move(WT, X, j, h, lo, hi)  # eqs. 7-8: both parts move towards x(t)


# ---------------------------------------------------------------------------------------------
# Batch SOM.


@njit(cache=True, nogil=True)
def batch_accumulate(X, winners, sums, counts):  # pragma: no cover - compiled
    """Per-neuron sums and counts of the vectors each neuron wins (batch SOM), in place.

    The vectors are added in row order, as ``np.add.at`` does in the reference, so that the sums
    are bit-identical.

    Parameters
    ----------
    X : ndarray, shape (n_samples, n_features)
    winners : ndarray of int64, shape (n_samples,)
    sums : ndarray, shape (n_neurons, n_features)
    counts : ndarray, shape (n_neurons,)
    """
    sums[:] = 0.0
    counts[:] = 0.0
    d = X.shape[1]
    for r in range(X.shape[0]):
        w = winners[r]
        counts[w] += 1.0
        for k in range(d):
            sums[w, k] += X[r, k]
