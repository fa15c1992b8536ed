r"""A linear solve for the dynamic plant's small systems, in one fixed order on every machine.

The dynamic plant solves :math:`\mathbf M(q)\,\ddot q = \boldsymbol\tau - \mathbf h(q, \dot q)`
(6 x 6 for the PUMA 560) at every 1 kHz tick. ``numpy.linalg.solve`` hands that to LAPACK's
``dgesv`` in OpenBLAS, whose kernels (chosen by the CPU: Haswell, Zen, Sandybridge, ...) sum in
different orders; the last bits differ and a closed loop of thousands of ticks amplifies them
(issue 20). :func:`solve_small` is Gaussian elimination with partial pivoting (the algorithm of
``dgesv``, Golub and Van Loan, *Matrix Computations*, 4th ed., alg. 3.4.1), compiled by numba
without ``fastmath``: no reassociation and no fused multiply-add contraction, so every CPU does
the same operations in the same order and rounds them the same way (IEEE 754 double). As plain
Python (``NUMBA_DISABLE_JIT=1``) it gives the same bits.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["solve_small"]


@njit(cache=True, nogil=True)
def _solve(A, b):  # pragma: no cover - compiled
    n = b.shape[0]
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        best = abs(M[k, k])
        for i in range(k + 1, n):
            v = abs(M[i, k])
            if v > best:
                best, p = v, i
        if best == 0.0:
            return x, False
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        piv = M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] / piv
            for j in range(k + 1, n):
                M[i, j] = M[i, j] - f * M[k, j]
            x[i] = x[i] - f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s = s - M[k, j] * x[j]
        x[k] = s / M[k, k]
    return x, True


def solve_small(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b, by Gaussian elimination with partial pivoting in a fixed order.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Float64, a small dense matrix (the joint-space inertia M(q)).
    b : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    numpy.linalg.LinAlgError
        ``A`` is singular (a zero pivot), as ``numpy.linalg.solve`` says.
    """
    x, ok = _solve(np.ascontiguousarray(A, dtype=np.float64), np.asarray(b, dtype=np.float64))
    if not ok:
        raise np.linalg.LinAlgError(f"solve_small: the {len(b)} x {len(b)} matrix is singular")
    return x
