"""The two building blocks every SOM kernel shares: a masked squared distance and an argmin.

Split from :mod:`vqtam.som.kernels` (training) so that :mod:`vqtam.som.winner_kernels` (the
winner search, eq. 6) uses the very same operations without importing the training kernels:
the same additions in the same order, so training and search agree bit for bit.
"""

from __future__ import annotations

from numba import njit

__all__ = ["_argmin_keys", "_sq_dist"]


@njit(cache=True, nogil=True)
def _sq_dist(WT, X, j, active, mask_w, dist):  # pragma: no cover - compiled
    """dist[i] = sum_a m_a (X[j, k_a] - WT[k_a, i])^2, summed in the order of ``active``.

    Four features per pass over the neurons: the same additions in the same order as one
    feature per pass, with a quarter of the loads and stores of ``dist``.
    """
    n = WT.shape[1]
    na = active.shape[0]
    for i in range(n):
        dist[i] = 0.0
    a = 0
    while a + 4 <= na:
        k0 = active[a]
        k1 = active[a + 1]
        k2 = active[a + 2]
        k3 = active[a + 3]
        x0 = X[j, k0]
        x1 = X[j, k1]
        x2 = X[j, k2]
        x3 = X[j, k3]
        m0 = mask_w[a]
        m1 = mask_w[a + 1]
        m2 = mask_w[a + 2]
        m3 = mask_w[a + 3]
        for i in range(n):
            e0 = x0 - WT[k0, i]
            e1 = x1 - WT[k1, i]
            e2 = x2 - WT[k2, i]
            e3 = x3 - WT[k3, i]
            dist[i] = (((dist[i] + m0 * e0 * e0) + m1 * e1 * e1) + m2 * e2 * e2) + m3 * e3 * e3
        a += 4
    while a < na:
        k = active[a]
        xk = X[j, k]
        m = mask_w[a]
        for i in range(n):
            e = xk - WT[k, i]
            dist[i] += m * e * e
        a += 1


@njit(cache=True, nogil=True)
def _argmin_keys(keys):  # pragma: no cover - compiled
    """First index of the minimum of ``keys``, the int64 bits of non-negative distances.

    For floats >= +0 the order of the bit patterns is the order of the values, and integer
    minima vectorise where float ones do not (no fast-math); ties go to the lowest index,
    exactly like a scan with a strict ``<``.
    """
    n = keys.shape[0]
    mn = keys[0]
    for i in range(1, n):
        mn = min(mn, keys[i])
    win = n
    for i in range(n):
        win = min(win, i if keys[i] == mn else n)
    return win
