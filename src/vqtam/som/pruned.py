r"""The fused batch pass with exact pruning of neuron blocks, for structured samples.

Samples that follow a trajectory (delay vectors) arrive in runs of neighbours, and a trained map
keeps lattice neighbours close in input space. For a tile of consecutive samples (centre
:math:`\bar u`, radius R in the scaled space of :mod:`vqtam.som.screen`) and a block of lattice
neighbours (centre c, radius r), every neuron v of the block and sample u of the tile satisfy

.. math:: \|u - v\| \ge \|\bar u - c\| - R - r = L,

and every sample's best squared distance is at most :math:`B = (R + \|\bar u - v_0\|)^2`, v_0 the
neuron of the nearest block nearest to the centre. A block with :math:`L^2 > B + 4E + M` (E, M
the screen's rounding bounds at the tile's largest sample norm, all with relative margins of
1e-9 for the float64 arithmetic of the bounds) holds no neuron that could be the best score or a
candidate of any sample of the tile, so its scores are not computed; the remaining blocks' scores
and the decision are those of :func:`vqtam.som.screen.screen_core`, ties in the float64 re-check
going to the lowest neuron index. The winners, and so the sums, are identical to the exhaustive
pass. Uniform data gain nothing (no block is ever skipped) and pay about 2 % for the bounds.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .screen import _U32, _U64, screen_threshold

__all__ = [
    "block_order",
    "bound_constants",
    "kept_fraction",
    "prepare_blocks",
    "probe_tiles",
    "pruned_rows",
]

# Prune only when a probe of every PROBE_STEP-th tile keeps at most this fraction of the
# columns: the bounds cost about a third of the products of a tile, so a pass that skips little
# is slower than the exhaustive one (uniform data: 34 against 26 ms per epoch).
PRUNE_BELOW = 0.7
PROBE_STEP = 16


def bound_constants(K: int, n_active: int, V: float) -> tuple[float, float, float, float]:
    """c1, c2, eta and eps of the screen's error bounds (:mod:`vqtam.som.screen`)."""
    g = K * _U32 / (1.0 - K * _U32)
    rho = _U32 + 4.0 * _U64
    c1 = (2.0 * g * (1.0 + rho) ** 2 + 4.02 * rho) * 1.01
    c2 = (g * (1.0 + 3.01 * _U32) + 3.01 * _U32) * 1.01
    eta = 4.0 * (K + 2) * 2.0**-126 * (1.0 + V) ** 2
    eps = (n_active + 3) * _U64 / (1.0 - (n_active + 3) * _U64)
    return c1, c2, eta, eps


# Samples per tile: 64 consecutive rows (the bounds and the sgemm call are paid per tile; 64
# measured 7 % faster than 32 on smooth delay vectors, 128 no better).
TILE_ROWS = 64
# Side of a block of lattice neighbours, lattice units (4 x 4 neurons on a rect lattice).
BLOCK_SIDE = 4.0


def block_order(positions: np.ndarray, side: float = BLOCK_SIDE) -> tuple[np.ndarray, np.ndarray]:
    """Neurons grouped into square cells of the lattice, and the cells' bounds in that order.

    Returns
    -------
    perm : ndarray of int64, shape (n_neurons,)
        Neuron indices, cell by cell.
    starts : ndarray of int64, shape (n_blocks + 1,)
        Block b is ``perm[starts[b]:starts[b + 1]]``.
    """
    cell = np.floor(np.asarray(positions, dtype=np.float64) / side).astype(np.int64)
    perm = np.lexsort((np.arange(len(cell)), cell[:, 0], cell[:, 1])).astype(np.int64)
    key = cell[perm]
    change = np.flatnonzero(np.any(key[1:] != key[:-1], axis=1)) + 1
    return perm, np.concatenate([[0], change, [len(perm)]]).astype(np.int64)


def prepare_blocks(search, W: np.ndarray, perm: np.ndarray, starts: np.ndarray):
    """Per-epoch block data: the scaled float64 weights in block order, the block centres and
    their radii (rounded up).

    Returns
    -------
    vp : ndarray, shape (n_neurons, n_active)
    C : ndarray, shape (n_blocks, n_active)
    rho : ndarray, shape (n_blocks,)
    """
    v = (W[:, search.active] - search.centre) * np.sqrt(search.mask_w) * search.scale
    vp = np.ascontiguousarray(v[perm])
    sizes = np.diff(starts)
    C = np.add.reduceat(vp, starts[:-1], axis=0) / sizes[:, None]
    off = vp - np.repeat(C, sizes, axis=0)
    rho = np.sqrt(np.maximum.reduceat(np.einsum("ij,ij->i", off, off), starts[:-1]))
    return vp, C, rho * (1.0 + 1e-9) + 1e-300


@njit(cache=True, nogil=True)
def _tile_columns(  # pragma: no cover - compiled
    X32, U, V, starts, perm, vp, C, rho, s, e, xbar, dc, keep, colmap, c1, c2, eta, eps
):
    """Columns (block order) that rows s..e-1 must score: ``keep`` (positions in ``perm``) and
    ``colmap`` (neurons); returns their number. See the module docstring for the bound."""
    na = vp.shape[1]
    nb = starts.shape[0] - 1
    m = e - s
    V2 = V * V
    # the tile's centre and radius from the float32 samples, which lie within rho32 * U_r of
    # the float64 ones (so the radius grows by at most 2 rho32 max U_r)
    rho32 = _U32 + 4.0 * _U64
    for a in range(na):
        xbar[a] = 0.0
    umax = 0.0
    for r in range(s, e):
        umax = max(umax, U[r])
        for a in range(na):
            xbar[a] += np.float64(X32[r, a])
    for a in range(na):
        xbar[a] /= m
    R2 = 0.0
    for r in range(s, e):
        q = 0.0
        for a in range(na):
            t = np.float64(X32[r, a]) - xbar[a]
            q += t * t
        R2 = max(R2, q)
    nx = 0.0
    for a in range(na):
        nx += xbar[a] * xbar[a]
    # absolute slack for the float64 rounding of the distances below (about 1e-15 of the
    # magnitudes, which are at most ||xbar|| + V)
    slack = 1e-12 * (1.0 + np.sqrt(nx) + V)
    R = np.sqrt(R2) * (1.0 + 1e-9) + 2.02 * rho32 * umax + slack
    b0 = 0
    for b in range(nb):
        q = 0.0
        for a in range(na):
            t = xbar[a] - C[b, a]
            q += t * t
        dc[b] = np.sqrt(q) * (1.0 - 1e-9) - slack
        if dc[b] < dc[b0]:
            b0 = b
    near = np.inf
    for j in range(starts[b0], starts[b0 + 1]):
        q = 0.0
        for a in range(na):
            t = xbar[a] - vp[j, a]
            q += t * t
        near = min(near, q)
    # every row's best score is at most B + E; a skipped neuron's score at least L^2 - E,
    # which must exceed every row's threshold (at most B + 3E + M, raised by the rounding
    # of the threshold to float32)
    B = ((R + np.sqrt(near) * (1.0 + 1e-9) + slack) ** 2) * (1.0 + 1e-9)
    E = c1 * umax * V + c2 * (V2 + umax * umax) + eta
    M = 2.0 * eps * ((B + 2.0 * E) * 1.000001) / (1.0 - eps)
    lim = (B + 4.0 * E + M) * (1.0 + 1e-6)
    ncol = 0
    for b in range(nb):
        L = dc[b] - R - rho[b] - slack
        if b != b0 and L > 0.0 and L * L * (1.0 - 1e-9) > lim:
            continue  # no neuron of this block can be a candidate of any row of the tile
        for j in range(starts[b], starts[b + 1]):
            keep[ncol] = j
            colmap[ncol] = perm[j]
            ncol += 1
    return ncol


def probe_tiles(X32: np.ndarray, U: np.ndarray, n_active: int, step: int) -> tuple:
    """The samples' side of the probe of :func:`kept_fraction`, the same for every epoch.

    For every ``step``-th tile of :data:`TILE_ROWS` rows (the last one may be short): the
    centre of its float32 samples, its largest sample norm and its radius before the slack,
    as :func:`_tile_columns` computes them (every sum runs over a leading axis, which NumPy
    adds in order, as the kernel does).

    Returns
    -------
    xT : ndarray, shape (n_active, n_tiles)
        The tiles' centres, one column per tile.
    umax, radius, nx : ndarray, shape (n_tiles,)
        Largest U of the tile, sqrt(R2) (1 + 1e-9) + 2.02 rho32 umax, and ||centre||^2.
    """
    N = X32.shape[0]
    first = np.arange(0, N, TILE_ROWS * step)
    parts = []
    n_full = int(np.count_nonzero(first + TILE_ROWS <= N))
    if n_full:
        parts.append((first[:n_full], TILE_ROWS))
    if n_full < first.size:  # the last tile is short
        parts.append((first[n_full:], N - int(first[-1])))
    rho32 = _U32 + 4.0 * _U64
    out = []
    for starts_t, m in parts:
        rows = starts_t[:, None] + np.arange(m)  # (t, m)
        T = X32[rows, :n_active].astype(np.float64)  # (t, m, na)
        xbar = np.add.reduce(T, axis=1) / m  # in row order
        umax = U[rows].max(axis=1)
        D = np.ascontiguousarray((T - xbar[:, None, :]).transpose(2, 0, 1))  # (na, t, m)
        R2 = np.add.reduce(D * D, axis=0).max(axis=1)
        xT = np.ascontiguousarray(xbar.T)
        nx = np.add.reduce(xT * xT, axis=0)
        out.append((xT, umax, np.sqrt(R2) * (1.0 + 1e-9) + 2.02 * rho32 * umax, nx))
    if not out:
        e = np.empty(0)
        return np.empty((n_active, 0)), e, e, e
    xT, umax, radius, nx = (np.concatenate(v, axis=-1) for v in zip(*out, strict=True))
    return xT, umax, radius, nx


def kept_fraction(
    X32, U, V, starts, perm, vp, C, rho, c1, c2, eta, eps, step, tiles=None
) -> float:
    """Fraction of the columns that every ``step``-th tile would score (a probe).

    The count of :func:`_tile_columns` for each probed tile, computed for all of them at once
    in NumPy with the same operations in the same order, so the counts are the compiled
    bound's, tile for tile. ``tiles`` is :func:`probe_tiles` of these samples (computed here
    when not given; the batch pass keeps it for its epochs). Plain NumPy rather than a kernel:
    compiled, the probe cost 1.4 s of a cold start (0.5 s beside :func:`pruned_rows`).
    """
    na = vp.shape[1]
    xT, umax, radius, nx = probe_tiles(X32, U, na, step) if tiles is None else tiles
    n_tiles = umax.shape[0]
    if n_tiles == 0:
        return 0.0
    sizes = np.diff(starts)
    slack = 1e-12 * (1.0 + np.sqrt(nx) + V)
    R = radius + slack
    G = xT[:, :, None] - np.ascontiguousarray(C.T)[:, None, :]  # (na, t, nb)
    dc = np.sqrt(np.add.reduce(G * G, axis=0)) * (1.0 - 1e-9) - slack[:, None]
    b0 = np.argmin(dc, axis=1)  # the first smallest, as the kernel's strict comparison
    # the nearest neuron of block b0: its members, padded with its last one
    width = int(sizes.max())
    members = starts[b0][:, None] + np.minimum(np.arange(width), sizes[b0][:, None] - 1)
    H = xT[:, :, None] - vp.T[:, members]  # (na, t, width)
    near = np.add.reduce(H * H, axis=0).min(axis=1)
    B = ((R + np.sqrt(near) * (1.0 + 1e-9) + slack) ** 2) * (1.0 + 1e-9)
    E = c1 * umax * V + c2 * (V * V + umax * umax) + eta
    M = 2.0 * eps * ((B + 2.0 * E) * 1.000001) / (1.0 - eps)
    lim = (B + 4.0 * E + M) * (1.0 + 1e-6)
    L = dc - R[:, None] - rho[None, :] - slack[:, None]
    skip = (L > 0.0) & (L * L * (1.0 - 1e-9) > lim[:, None])
    skip[np.arange(n_tiles), b0] = False
    kept = int(np.sum(sizes) * n_tiles - np.sum(skip * sizes[None, :]))
    return kept / max(n_tiles * perm.shape[0], 1)


@njit(cache=True, nogil=True)
def pruned_rows(  # pragma: no cover - compiled
    X, W, active, mask_w, X32, WTp, vp, perm, starts, C, rho, U, V, win, sums, counts, part, lo,
    hi,
):  # fmt: skip
    """Sums and counts of rows lo..hi-1 into ``sums[part]``, ``counts[part]`` (see the module
    docstring), or, when ``sums`` is empty, their winners into ``win`` (the search alone, as
    :func:`vqtam.som.screen.screen_core`); returns the number of rows re-checked in float64."""
    n = WTp.shape[1]
    K = X32.shape[1]
    na = active.shape[0]
    d = X.shape[1]
    nb = starts.shape[0] - 1
    g = K * _U32 / (1.0 - K * _U32)
    rho32 = _U32 + 4.0 * _U64
    c1 = (2.0 * g * (1.0 + rho32) ** 2 + 4.02 * rho32) * 1.01
    c2 = (g * (1.0 + 3.01 * _U32) + 3.01 * _U32) * 1.01
    eps = (na + 3) * _U64 / (1.0 - (na + 3) * _U64)
    eta = 4.0 * (K + 2) * 2.0**-126 * (1.0 + V) ** 2
    V2 = V * V
    Sbuf = np.empty(TILE_ROWS * n, dtype=np.float32)
    Wbuf = np.empty(K * n, dtype=np.float32)
    colmap = np.empty(n, dtype=np.int64)
    keep = np.empty(n, dtype=np.int64)
    xbar = np.empty(na)
    dc = np.empty(nb)
    kb = np.empty(1, dtype=np.int32)
    kf = kb.view(np.float32)
    big = np.int32(2147483647)
    accumulate = sums.shape[0] > 0
    if accumulate:
        for i in range(n):
            counts[part, i] = 0.0
            for k in range(d):
                sums[part, i, k] = 0.0
    n_checked = 0
    for s in range(lo, hi, TILE_ROWS):
        e = min(hi, s + TILE_ROWS)
        m = e - s
        ncol = _tile_columns(
            X32, U, V, starts, perm, vp, C, rho, s, e, xbar, dc, keep, colmap, c1, c2, eta, eps
        )
        if ncol == n:
            Wsel = WTp
        else:
            Wsel = Wbuf[: K * ncol].reshape((K, ncol))
            for k in range(K):
                for c in range(ncol):
                    Wsel[k, c] = WTp[k, keep[c]]
        S = Sbuf[: m * ncol].reshape((m, ncol))
        np.dot(X32[s:e], Wsel, S)
        Si = S.view(np.int32)
        for r in range(m):
            row = s + r
            mn = big
            for i in range(ncol):
                mn = min(mn, Si[r, i])
            idx = np.int32(ncol)
            for i in range(ncol):
                idx = min(idx, np.int32(i) if Si[r, i] == mn else np.int32(ncol))
            kb[0] = mn
            best = np.float64(kf[0])
            kf[0] = screen_threshold(best, U[row], c1, c2, V, V2, eta, eps)
            tk = kb[0]
            sec = big
            for i in range(ncol):
                sec = min(sec, Si[r, i] if np.int32(i) != idx else big)
            j_win = colmap[idx]
            if sec <= tk:
                n_checked += 1
                bd = np.inf
                bi = n
                for i in range(ncol):
                    if Si[r, i] <= tk:
                        j = colmap[i]
                        dsum = 0.0
                        for a in range(na):
                            k = active[a]
                            diff = X[row, k] - W[j, k]
                            dsum += mask_w[a] * diff * diff
                        if dsum < bd or (dsum == bd and j < bi):
                            bd = dsum
                            bi = j
                j_win = bi
            if not accumulate:
                win[row] = j_win
                continue
            counts[part, j_win] += 1.0
            for k in range(d):
                sums[part, j_win, k] += X[row, k]
    return n_checked
