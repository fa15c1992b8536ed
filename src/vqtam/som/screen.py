r"""Exact winner search for batch training: a float32 GEMM screen with a float64 re-check.

Batch training spends its time finding the winner (eq. 6) of every sample against every neuron.
The weighted squared distance is

.. math:: D_i = \sum_a m_a (x_a - w_{ia})^2 = \|u\|^2 + \|v_i\|^2 - 2\, u \cdot v_i, \qquad
          u_a = \sqrt{m_a} (x_a - c_a) s, \quad v_{ia} = \sqrt{m_a} (w_{ia} - c_a) s

for any centre c and scale s (a power of two). The screen computes the scores
:math:`\tilde S_i \approx s^2 D_i` as one float32 matrix product over augmented vectors
:math:`[u, 1, \|u\|^2] \cdot [-2 v_i, \|v_i\|^2, 1]`, in blocks of rows that stay in cache,
one block loop per thread (:func:`vqtam.som._parallel.run_rows`) and BLAS on one thread. For
each sample it takes the smallest score :math:`\tilde S_b` and a rigorous bound E on the
rounding error of every score,

.. math:: |\tilde S_i - s^2 D_i| \le E = c_1 \|u\| V + c_2 (\|u\|^2 + V^2) + \eta, \qquad
          V = \max_i \|v_i\|,

with :math:`c_1 = 2\gamma_K (1 + \rho)^2 + 4.02 \rho`, :math:`c_2 = \gamma_K (1 + 3.01 u) +
3.01 u` (u = 2^-24, :math:`\gamma_K = K u / (1 - K u)` for the K = n_active + 2 terms of a
float32 dot product summed in any order, with or without FMA, :math:`\rho = u + 4 \cdot
2^{-53}` for rounding the float64 centred values to float32), both raised by 1 %, and
:math:`\eta` a margin for float32 underflow. Every neuron whose score is within
:math:`2E + M` of the best is a *candidate*, where M covers the rounding of the float64
distances themselves (relative error at most :math:`\gamma_{n_a + 3}` in double precision).
If the best is the only candidate (all but about 1 sample in 2,000 on uniform data), it is the
winner of the float64 direct difference form; otherwise the candidates' float64 distances are
computed exactly as :func:`vqtam.som.kernels.winners_direct` computes them (same operations, same
order) and the smallest wins, ties to the lowest index. The winners are therefore *identical* to
those of the direct float64 search, not approximately equal.

Assumptions: the BLAS ``sgemm`` behind ``np.dot`` computes every entry as a sum of its K float32
products (true of OpenBLAS, MKL and every BLAS with a conventional kernel; a Strassen-type
sgemm would void the bound). Data whose centred values or weights would overflow float32 are
searched in float64 directly.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import kernels
from ._parallel import run_parts, run_rows, split_rows

__all__ = [
    "CHUNK",
    "NO_COUNTS",
    "NO_SUMS",
    "NO_WINNERS",
    "ScreenedSearch",
    "scratch",
    "screen_core",
]

_U32 = 2.0**-24
_U64 = 2.0**-53
# Rows per block of the product: 32 rows x 400 neurons of float32 scores stay in L1/L2 (measured
# fastest on 2 cores for 20 x 20 neurons and 18 features; 16-128 are within 10 %).
CHUNK = 32
# Largest centred, scaled weight norm screened in float32; beyond it the epoch runs in float64.
_V_MAX = 2.0**40


@njit(cache=True, nogil=True)
def _prepare_samples(X, active, mask_w, centre, scale, X32, U, lo, hi):  # pragma: no cover
    """X32[r] = [u_r (float32), 1, ||u_r||^2]; U[r] = ||u_r|| (float64, rounded up)."""
    na = active.shape[0]
    for r in range(lo, hi):
        q = 0.0
        q32 = 0.0
        for a in range(na):
            v = (X[r, active[a]] - centre[a]) * np.sqrt(mask_w[a]) * scale
            f = np.float32(v)
            X32[r, a] = f
            q += v * v
            q32 += np.float64(f) * np.float64(f)
        X32[r, na] = np.float32(1.0)
        X32[r, na + 1] = np.float32(q32)
        U[r] = np.sqrt(q) * (1.0 + 1e-12)


@njit(cache=True, nogil=True)
def _centre_and_range(X, active, c):  # pragma: no cover - compiled
    """c = mean of the active columns (``c`` zeros on entry); returns the largest |x - c|.

    ``c`` comes from the caller: an allocation in a kernel compiles an implementation of its
    own on a cold cache (0.25 s here)."""
    N = X.shape[0]
    na = active.shape[0]
    for r in range(N):
        for a in range(na):
            c[a] += X[r, active[a]]
    for a in range(na):
        c[a] /= max(N, 1)
    amax = 0.0
    for r in range(N):
        for a in range(na):
            amax = max(amax, abs(X[r, active[a]] - c[a]))
    return amax


def scratch(parts: int, n_neurons: int) -> tuple[np.ndarray, np.ndarray]:
    """Scratch of :func:`screen_core` for ``parts`` row ranges run at once.

    Returns
    -------
    S : ndarray of float32, shape (parts, CHUNK + 1, n_neurons)
        Per part: the scores of a block of rows, then one row whose first entry converts a
        float32 key to its bits and back.
    Si : ndarray of int32, same shape
        The same memory read as int32 (the bits of the scores).

    Made here rather than in the kernel: an allocation or a ``view`` compiles an
    implementation of its own in every process with a cold cache (0.4 s together).
    """
    S = np.empty((parts, CHUNK + 1, n_neurons), dtype=np.float32)
    return S, S.view(np.int32)


#: ``win`` of :func:`screen_core` when it accumulates sums; ``sums`` and ``counts`` when it
#: writes winners (one type each, so both uses share one compilation).
NO_WINNERS = np.empty(0, dtype=np.int64)
NO_SUMS, NO_COUNTS = np.empty((0, 0, 0)), np.empty((0, 0))


@njit(cache=True, nogil=True, inline="always")
def screen_threshold(best, Ur, c1, c2, V, V2, eta, eps):  # pragma: no cover - compiled
    """The float32 key up to which a neuron may still be the exact winner of a sample.

    ``best`` is the sample's smallest float32 key (as float64), ``Ur`` its bound term; every
    neuron whose key is at most the returned float32 value is re-checked in float64. The
    float64 threshold (the error bound E on both keys and the margin M of the key's own
    rounding) is rounded up to float32, never down.
    """
    E = c1 * Ur * V + c2 * (V2 + Ur * Ur) + eta
    M = 2.0 * eps * (max(best + E, 0.0) * 1.000001) / (1.0 - eps)
    thr = max(best + 2.0 * E + M, 0.0) * (1.0 + 4.0 * _U64)
    t32 = np.float32(thr)
    if np.float64(t32) < thr:
        t32 = np.nextafter(t32, np.float32(np.inf))
    return t32


@njit(cache=True, nogil=True)
def screen_core(  # pragma: no cover - compiled
    X, W, active, mask_w, X32, WT32, U, V, win, sums, counts, S_all, Si_all, part, lo, hi
):
    """Winners of rows lo..hi-1 into ``win``, or, when ``sums`` is not empty, added to
    ``sums[part]`` and ``counts[part]`` (the fused pass of :mod:`vqtam.som.fused`);
    returns the number of rows re-checked in float64. ``S_all[part]``, ``Si_all[part]``
    are this part's :func:`scratch`; :data:`NO_WINNERS`, :data:`NO_SUMS` and
    :data:`NO_COUNTS` stand for the unused outputs."""
    n = WT32.shape[1]
    na = active.shape[0]
    K = X32.shape[1]
    g = K * _U32 / (1.0 - K * _U32)
    rho = _U32 + 4.0 * _U64
    c1 = (2.0 * g * (1.0 + rho) ** 2 + 4.02 * rho) * 1.01
    c2 = (g * (1.0 + 3.01 * _U32) + 3.01 * _U32) * 1.01
    eps = (na + 3) * _U64 / (1.0 - (na + 3) * _U64)
    eta = 4.0 * (K + 2) * 2.0**-126 * (1.0 + V) ** 2
    V2 = V * V
    S = S_all[part]
    Si = Si_all[part]
    kb = Si[CHUNK]  # one float32 key as its bits (kb[0]) and as a float (kf[0])
    kf = S[CHUNK]
    big = np.int32(2147483647)
    accumulate = sums.shape[0] > 0
    d = X.shape[1]
    if accumulate:
        for i in range(n):
            counts[part, i] = 0.0
            for k in range(d):
                sums[part, i, k] = 0.0
    n_checked = 0
    for s in range(lo, hi, CHUNK):
        e = min(hi, s + CHUNK)
        m = e - s
        np.dot(X32[s:e], WT32, S[:m])
        for r in range(m):
            # smallest score: scores are >= 0 up to rounding, and the int32 order of the bits
            # of non-negative floats is their order (a negative score, |score| <= E, can only
            # make the threshold larger, never drop a candidate; see the tests)
            mn = big
            for i in range(n):
                mn = min(mn, Si[r, i])
            idx = np.int32(n)
            for i in range(n):
                idx = min(idx, np.int32(i) if Si[r, i] == mn else np.int32(n))
            kb[0] = mn
            best = np.float64(kf[0])
            kf[0] = screen_threshold(best, U[s + r], c1, c2, V, V2, eta, eps)
            tk = kb[0]
            # second smallest key, without the best: the best is certain iff it exceeds tk
            sec = big
            for i in range(n):
                sec = min(sec, Si[r, i] if np.int32(i) != idx else big)
            if sec <= tk:
                n_checked += 1
                row = s + r
                bd = np.inf
                bi = 0
                for i in range(n):
                    if Si[r, i] <= tk:
                        dsum = 0.0
                        for a in range(na):
                            k = active[a]
                            diff = X[row, k] - W[i, k]
                            dsum += mask_w[a] * diff * diff
                        if dsum < bd:
                            bd = dsum
                            bi = i
                idx = bi
            if accumulate:
                row = s + r
                counts[part, idx] += 1.0
                for k in range(d):
                    sums[part, idx, k] += X[row, k]
            else:
                win[s + r] = idx
    return n_checked


class ScreenedSearch:
    """Winners of fixed samples against changing weights, identical to the float64 search.

    Prepare once per data set, call once per epoch. BLAS must be limited to one thread around
    the calls (:func:`vqtam.som._parallel.one_blas_thread`), as in
    :func:`vqtam.som.train.train_batch`.

    Parameters
    ----------
    X : ndarray, shape (n_samples, n_features)
        Training vectors, float64, C-contiguous.
    active : ndarray of int64, shape (n_active,)
        Features of the winner search.
    mask_w : ndarray, shape (n_active,)
        Their weights (> 0).

    Attributes
    ----------
    n_rechecked : int
        Samples whose winner the last call settled in float64 (not certain from the screen).
    """

    def __init__(self, X: np.ndarray, active: np.ndarray, mask_w: np.ndarray) -> None:
        self.X = X
        self.active = np.ascontiguousarray(active, dtype=np.int64)
        self.mask_w = np.ascontiguousarray(mask_w, dtype=np.float64)
        self.centre = np.zeros(self.active.size)
        amax = _centre_and_range(X, self.active, self.centre)
        amax *= float(np.sqrt(self.mask_w.max())) if self.mask_w.size else 0.0
        # the centred, weighted samples overflow float64 only for data near 1e308: search those
        # in float64 directly
        self._screen = bool(np.isfinite(amax))
        # power of two that brings the centred samples to [1, 2) in magnitude: exact in float64
        self.scale = 2.0 ** -np.floor(np.log2(amax)) if amax > 0 and self._screen else 1.0
        self.X32 = np.empty((len(X), self.active.size + 2), dtype=np.float32)
        self.U = np.empty(len(X))
        run_rows(
            _prepare_samples,
            len(X),
            X,
            self.active,
            self.mask_w,
            self.centre,
            self.scale,
            self.X32,
            self.U,
        )
        self.n_rechecked = 0
        #: The samples' side of the pruned pass's probe (:func:`vqtam.som.pruned.probe_tiles`),
        #: computed at its first epoch.
        self.probe_tiles = None

    def weights32(self, W: np.ndarray) -> tuple[np.ndarray, float] | None:
        """Augmented float32 weights [-2 v_i, ||v_i||^2, 1] (transposed) and the bound V.

        ``None`` when the centred weights could overflow float32 (or are not finite): the
        caller then searches in float64 directly.

        Returns
        -------
        WT32 : ndarray of float32, shape (n_active + 2, n_neurons)
        V : float
            Upper bound of the centred, scaled weight norms.
        """
        v = (W[:, self.active] - self.centre) * np.sqrt(self.mask_w) * self.scale
        V = float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v)))) * (1.0 + 1e-12)
        if not (self._screen and V <= _V_MAX):  # also NaN
            return None
        v32 = v.astype(np.float32)
        WT32 = np.empty((self.active.size + 2, W.shape[0]), dtype=np.float32)
        WT32[:-2] = -2.0 * v32.T
        WT32[-2] = np.einsum("ij,ij->i", v32.astype(np.float64), v32.astype(np.float64))
        WT32[-1] = 1.0
        return WT32, V

    def direct(self, W: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Winners by the float64 direct search (:func:`vqtam.som.kernels.winners_rows`)."""
        self.n_rechecked = len(out)
        WTa = np.ascontiguousarray(W[:, self.active].T)
        Xa = np.ascontiguousarray(self.X[:, self.active])
        dist = np.empty(len(out))
        run_rows(kernels.winners_rows, len(out), WTa, Xa, self.mask_w, out, dist)
        return out

    def __call__(self, W: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Write the winner of every sample against ``W`` (n_neurons, n_features) into ``out``.

        Returns
        -------
        ndarray of int64, shape (n_samples,)
            ``out``.
        """
        screen = self.weights32(W)
        if screen is None:
            return self.direct(W, out)
        WT32, V = screen
        args = (self.X, np.ascontiguousarray(W), self.active, self.mask_w, self.X32, WT32)
        bounds = split_rows(len(out), 4 * CHUNK)
        S, Si = scratch(len(bounds) - 1, W.shape[0])
        tail = (self.U, V, out, NO_SUMS, NO_COUNTS, S, Si)
        self.n_rechecked = int(sum(run_parts(screen_core, bounds, *args, *tail)))
        return out
