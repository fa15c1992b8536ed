"""Compiled winner search (eq. 6): one input, a few rows, row ranges for the thread pool.

Every function here finds, for each input row, the neuron whose active weights are nearest
(``sum_a m_a (x_{k_a} - w_{k_a, i})^2``, ties to the lowest index) with the distances of
:func:`vqtam.som.kernel_primitives._sq_dist`, so that the winners the training kernels
(:mod:`vqtam.som.kernels`) find and the ones found here are the same bits. Re-exported by
:mod:`vqtam.som.kernels`, their old home.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kernel_primitives import _argmin_keys, _sq_dist

__all__ = [
    "FEW_ROWS",
    "winner_one",
    "winner_sq_dist",
    "winners_direct",
    "winners_few",
    "winners_rows",
]


@njit(cache=True, nogil=True)
def winner_one(WTa, x, mask_w):  # pragma: no cover - compiled
    """Winner (eq. 6) of one vector against the active rows of the weights.

    Parameters
    ----------
    WTa : ndarray, shape (n_active, n_neurons)
        Active features of the transposed weights.
    x : ndarray, shape (n_active,)
    mask_w : ndarray, shape (n_active,)

    Returns
    -------
    int
    """
    d, n = WTa.shape
    win = 0
    best = np.inf
    for i in range(n):
        s = 0.0
        for a in range(d):
            diff = x[a] - WTa[a, i]
            s += mask_w[a] * diff * diff
        if s < best:
            best = s
            win = i
    return win


#: Inputs of at most this many rows take :func:`winners_few`.
FEW_ROWS = 32


def winners_few(
    WT: np.ndarray, X: np.ndarray, active: np.ndarray, mask_w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Winners (eq. 6) of a few rows with the online kernel's own compiled search.

    One call of :func:`_sq_dist` and :func:`_argmin_keys` per row: the same additions in the
    same order as :func:`winners_rows`, ties to the lowest index, so the same winners and
    bit-identical distances; after online training it compiles nothing (the quantisation
    error of a small training set, one row of ``winner``), where :func:`winners_rows` is one
    more kernel to compile on a cold cache. A few microseconds per row.

    Parameters
    ----------
    WT : ndarray, shape (n_features, n_neurons)
        Transposed weights (C-contiguous float64).
    X : ndarray, shape (n_samples, n_features)
        C-contiguous float64.
    active : ndarray of int64, shape (n_active,)
    mask_w : ndarray, shape (n_active,)

    Returns
    -------
    winners : ndarray of int64, shape (n_samples,)
    sq_dist : ndarray, shape (n_samples,)
    """
    dist = np.empty(WT.shape[1])
    bits = dist.view(np.int64)
    win = np.empty(len(X), dtype=np.int64)
    out = np.empty(len(X))
    for j in range(len(X)):
        _sq_dist(WT, X, j, active, mask_w, dist)
        w = _argmin_keys(bits)
        win[j] = w
        out[j] = dist[w]
    return win, out


@njit(cache=True, nogil=True)
def winners_rows(WTa, Xa, mask_w, out, dist_out, lo, hi):  # pragma: no cover - compiled
    """Winners (eq. 6) of rows lo..hi-1 of ``Xa``, in the direct difference form.

    The distance of every row is summed over the active features in order, exactly as in the
    training kernel; ties go to the lowest index. Releases the GIL, so that
    :func:`vqtam.som._parallel.run_rows` can run parts of the rows in threads.

    Parameters
    ----------
    WTa : ndarray, shape (n_active, n_neurons)
    Xa : ndarray, shape (n_samples, n_active)
    mask_w : ndarray, shape (n_active,)
    out : ndarray of int64, shape (n_samples,)
        Winner index of each row, written in place.
    dist_out : ndarray, shape (n_samples,)
        Weighted squared distance to the winner, written in place.
    lo, hi : int
        Row range.
    """
    d, n = WTa.shape
    dist = np.empty(n)
    for r in range(lo, hi):
        for i in range(n):
            dist[i] = 0.0
        for a in range(d):
            xk = Xa[r, a]
            m = mask_w[a]
            for i in range(n):
                diff = xk - WTa[a, i]
                dist[i] += m * diff * diff
        win = 0
        best = dist[0]
        for i in range(1, n):
            if dist[i] < best:
                best = dist[i]
                win = i
        out[r] = win
        dist_out[r] = best


@njit(cache=True, nogil=True)
def winner_sq_dist(W, X, active, mask_w, win, dist_out, lo, hi):  # pragma: no cover - compiled
    """dist_out[r] = sum_a m_a (X[r, active[a]] - W[win[r], active[a]])^2 for rows lo..hi-1.

    The same operations in the same order as :func:`winners_rows` on the active columns, so
    the distances are bit-identical to the ones it returns for the same winners. The columns
    are read through ``active``: the arrays need not be restricted to them (a copy) first.

    Parameters
    ----------
    W : ndarray, shape (n_neurons, n_features)
    X : ndarray, shape (n_samples, n_features)
    active : ndarray of int64, shape (n_active,)
        Columns of the distance.
    mask_w : ndarray, shape (n_active,)
    win : ndarray of int64, shape (n_samples,)
    dist_out : ndarray, shape (n_samples,)
    lo, hi : int
    """
    na = active.shape[0]
    for r in range(lo, hi):
        i = win[r]
        s = 0.0
        for a in range(na):
            k = active[a]
            diff = X[r, k] - W[i, k]
            s += mask_w[a] * diff * diff
        dist_out[r] = s


@njit(cache=True, nogil=True)
def winners_direct(WTa, Xa, mask_w, out, dist_out):  # pragma: no cover - compiled
    """Winners (eq. 6) of all rows of ``Xa``: :func:`winners_rows` over the whole range.

    Parameters
    ----------
    WTa : ndarray, shape (n_active, n_neurons)
    Xa : ndarray, shape (n_samples, n_active)
    mask_w : ndarray, shape (n_active,)
    out : ndarray of int64, shape (n_samples,)
    dist_out : ndarray, shape (n_samples,)
    """
    winners_rows(WTa, Xa, mask_w, out, dist_out, 0, Xa.shape[0])
