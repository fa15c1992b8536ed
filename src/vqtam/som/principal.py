"""Principal directions of a small point cloud in one fixed order of operations (no LAPACK).

The manifold projection of the local models (:mod:`vqtam.som.local`) takes, at every neuron,
the principal directions of the inputs it and its neighbours won. ``numpy.linalg.svd`` hands
that to LAPACK in OpenBLAS, whose kernel (chosen by the CPU) changes the last bits of the
directions, and the closed loop at 1 kHz amplifies them (issue 20). Here the directions come
from the cyclic Jacobi eigenvalue method (Golub and Van Loan, *Matrix Computations*, 4th ed.,
sec. 8.5; the rotation of Numerical Recipes, eqs. 11.1.8-11.1.10) on the smaller of the two
Gram matrices D^T D (d x d) and D D^T (m x m), built and rotated by compiled loops without
``fastmath``: the same operations in the same order on every CPU. Each direction's sign is
fixed (its largest entry positive), where an SVD's is arbitrary; the subspaces agree with
LAPACK's within 1e-10 (``tests/test_som_principal.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["principal_directions"]

_MAX_SWEEPS = 60


@njit(cache=True, nogil=True)
def _jacobi(A, V):  # pragma: no cover - compiled
    """Diagonalise the symmetric A in place (A -> diag), V its eigenvectors (columns)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            V[i, j] = 1.0 if i == j else 0.0
    for _ in range(_MAX_SWEEPS):
        off = 0.0
        diag = 0.0
        for p in range(n):
            diag += A[p, p] * A[p, p]
            for q in range(p + 1, n):
                off += A[p, q] * A[p, q]
        if off <= 1e-32 * diag or off == 0.0:
            return
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp = A[k, p]
                    akq = A[k, q]
                    A[k, p] = c * akp - s * akq
                    A[k, q] = s * akp + c * akq
                for k in range(n):
                    apk = A[p, k]
                    aqk = A[q, k]
                    A[p, k] = c * apk - s * aqk
                    A[q, k] = s * apk + c * aqk
                for k in range(n):
                    vkp = V[k, p]
                    vkq = V[k, q]
                    V[k, p] = c * vkp - s * vkq
                    V[k, q] = s * vkp + c * vkq


@njit(cache=True, nogil=True)
def _gram(D, rows):  # pragma: no cover - compiled
    """D D^T (rows=True, m x m) or D^T D (d x d), each entry summed in index order."""
    m, d = D.shape
    if rows:
        G = np.empty((m, m))
        for i in range(m):
            for j in range(i, m):
                s = 0.0
                for k in range(d):
                    s += D[i, k] * D[j, k]
                G[i, j] = s
                G[j, i] = s
    else:
        G = np.empty((d, d))
        for i in range(d):
            for j in range(i, d):
                s = 0.0
                for k in range(m):
                    s += D[k, i] * D[k, j]
                G[i, j] = s
                G[j, i] = s
    return G


@njit(cache=True, nogil=True)
def _right_vectors(D, U, w, order, r):  # pragma: no cover - compiled
    """v_j = D^T u_j / sqrt(w_j) for the first r of ``order`` (from the m x m Gram)."""
    m, d = D.shape
    out = np.zeros((r, d))
    for a in range(r):
        j = order[a]
        sj = math.sqrt(w[j])
        for k in range(d):
            s = 0.0
            for i in range(m):
                s += D[i, k] * U[i, j]
            out[a, k] = s / sj
    return out


def principal_directions(D: np.ndarray, residual_variance: float) -> np.ndarray:
    """The leading principal directions of centred points, as many as explain all but
    ``residual_variance`` of their variance.

    Parameters
    ----------
    D : ndarray, shape (m, d)
        Centred points (each column sums to about zero), not all zero.
    residual_variance : float in [0, 1)
        Variance left unexplained, a share of the total.

    Returns
    -------
    ndarray, shape (r, d)
        Orthonormal rows, strongest first, each with its largest-magnitude entry positive;
        r >= 1 is the smallest count whose residual share is at most ``residual_variance``.
    """
    D = np.ascontiguousarray(D, dtype=np.float64)
    m, d = D.shape
    rows = m < d
    G = _gram(D, rows)
    V = np.empty_like(G)
    _jacobi(G, V)
    w = np.maximum(np.diagonal(G).copy(), 0.0)
    order = np.argsort(-w, kind="stable")
    var = w[order]
    total = var.sum()
    residual = 1.0 - np.cumsum(var) / total
    r = int(np.argmax(residual <= residual_variance)) + 1
    r = min(r, int(np.count_nonzero(var > 0.0)) or 1)
    if rows:
        vt = _right_vectors(D, V, w, order.astype(np.int64), r)
    else:
        vt = np.ascontiguousarray(V[:, order[:r]].T)
    big = np.argmax(np.abs(vt), axis=1)
    signs = np.where(vt[np.arange(r), big] < 0.0, -1.0, 1.0)
    return vt * signs[:, None]
