r"""One pass of batch training: winners (eq. 6) and the per-neuron sums, tile by tile.

An epoch of the batch SOM needs, for every neuron j, the sum S_j and the number C_j of the
samples it wins. :func:`epoch_sums` computes them in one pass over tiles of
:data:`~vqtam.som.screen.CHUNK` samples: the float32 scores of a tile (one small GEMM that stays
in cache), the exact winner of each sample (the decision of
:class:`~vqtam.som.screen.ScreenedSearch`: float32 screen, float64 re-check of near-ties, so
the winners are identical to the float64 direct search) and its addition to S_j and C_j, while
the sample is still in cache. No score matrix, no winner array, no second pass over the data.

Each thread accumulates its contiguous part of the samples, in sample order, into its own sums;
the parts are then added in part order. With one part the sums are bit-identical to
``np.add.at`` in sample order (the reference); with p parts they differ from it by the rounding
of p - 1 additions per entry (relative 1e-16), the same for every run with the same number of
threads.
"""

from __future__ import annotations

import numpy as np

from . import kernels, pruned
from ._parallel import one_blas_thread, run_parts, split_rows
from .screen import CHUNK, NO_COUNTS, NO_SUMS, NO_WINNERS, ScreenedSearch, scratch, screen_core

__all__ = ["accumulate_chunk", "epoch_sums", "epoch_winners"]


def _reduce(parts: np.ndarray) -> np.ndarray:
    out = parts[0].copy()
    for p in parts[1:]:
        out += p
    return out


def epoch_sums(
    search: ScreenedSearch,
    W: np.ndarray,
    threads: int | None = None,
    blocks: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Per-neuron sums S_j and counts C_j of the samples of ``search`` against ``W``.

    BLAS must be limited to one thread around the call, as for
    :class:`~vqtam.som.screen.ScreenedSearch`.

    Parameters
    ----------
    search : ScreenedSearch
        The prepared samples X, shape (n_samples, n_features).
    W : ndarray, shape (n_neurons, n_features)
    threads : int, optional
        Most threads to use (default: :func:`~vqtam.som._parallel.n_workers`).
    blocks : (perm, starts), optional
        Neuron blocks of lattice neighbours (:func:`vqtam.som.pruned.block_order`): blocks
        that provably hold no candidate of a tile are not scored (same winners and sums).

    Returns
    -------
    sums : ndarray, shape (n_neurons, n_features)
    counts : ndarray, shape (n_neurons,)
    n_rechecked : int
        Samples whose winner the float64 re-check settled.
    """
    X = search.X
    n, d = W.shape
    screen = search.weights32(W)
    if screen is None:  # weights beyond float32: direct float64 search, then the sums
        win = search.direct(W, np.empty(len(X), dtype=np.int64))
        sums, counts = np.empty((n, d)), np.empty(n)
        kernels.batch_accumulate(X, win, sums, counts)
        return sums, counts, len(X)
    WT32, V = screen
    bounds = split_rows(len(X), min_rows=4 * CHUNK)
    if threads is not None and len(bounds) - 1 > threads:
        bounds = split_rows(len(X), min_rows=max(4 * CHUNK, -(-len(X) // max(threads, 1))))
    k = len(bounds) - 1
    sums = np.empty((k, n, d))
    counts = np.empty((k, n))
    pruning = _pruning(search, W, WT32, V, blocks)
    if pruning is not None:
        checked = run_parts(pruned.pruned_rows, bounds, *pruning, NO_WINNERS, sums, counts)
        return _reduce(sums), _reduce(counts), int(sum(checked))
    args = (X, np.ascontiguousarray(W), search.active, search.mask_w, search.X32, WT32)
    S, Si = scratch(k, n)
    checked = run_parts(screen_core, bounds, *args, search.U, V, NO_WINNERS, sums, counts, S, Si)
    return _reduce(sums), _reduce(counts), int(sum(checked))


def _pruning(search: ScreenedSearch, W, WT32, V, blocks) -> tuple | None:
    """The leading arguments of :func:`vqtam.som.pruned.pruned_rows` for ``W``, or None when
    the probe finds little to skip (the exhaustive pass is then faster) or no ``blocks``."""
    if blocks is None:
        return None
    perm, starts = blocks
    vp, C, rho = pruned.prepare_blocks(search, W, perm, starts)
    consts = pruned.bound_constants(search.X32.shape[1], search.active.size, V)
    if search.probe_tiles is None:  # the samples' side of the probe, kept for the epochs
        args = (search.X32, search.U, search.active.size, pruned.PROBE_STEP)
        search.probe_tiles = pruned.probe_tiles(*args)
    probe = (search.X32, search.U, V, starts, perm, vp, C, rho, *consts)
    if pruned.kept_fraction(*probe, pruned.PROBE_STEP, tiles=search.probe_tiles) > (
        pruned.PRUNE_BELOW
    ):
        return None
    WTp = np.ascontiguousarray(WT32[:, perm])
    head = (search.X, np.ascontiguousarray(W), search.active, search.mask_w, search.X32, WTp, vp)
    return (*head, perm, starts, C, rho, search.U, V)


def epoch_winners(search: ScreenedSearch, W: np.ndarray, blocks, out: np.ndarray) -> np.ndarray:
    """The winner of every sample of ``search`` against ``W`` into ``out`` (int64, n_samples),
    skipping the neuron blocks that provably hold no candidate, as :func:`epoch_sums` does
    (the same winners as ``search(W, out)``: exact). BLAS limited to one thread around it.

    Parameters
    ----------
    search : ScreenedSearch
    W : ndarray, shape (n_neurons, n_features)
    blocks : (perm, starts) or None
        :func:`vqtam.som.pruned.block_order` of the lattice; None searches exhaustively.
    out : ndarray of int64, shape (n_samples,)

    Returns
    -------
    ``out``
    """
    screen = search.weights32(W)
    pruning = None if screen is None else _pruning(search, W, *screen, blocks)
    if pruning is None:
        return search(W, out)
    bounds = split_rows(len(out), min_rows=4 * CHUNK)
    checked = run_parts(pruned.pruned_rows, bounds, *pruning, out, NO_SUMS, NO_COUNTS)
    search.n_rechecked = int(sum(checked))
    return out


def accumulate_chunk(
    X: np.ndarray, W: np.ndarray, active: np.ndarray, mask_w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """S_j and C_j of one chunk of samples, prepared and searched here (for Dask workers).

    One thread: Dask runs chunks in parallel. The sums are added in sample order, so they are
    bit-identical to ``np.add.at`` over the chunk.

    Parameters
    ----------
    X : ndarray, shape (n_rows, n_features)
    W : ndarray, shape (n_neurons, n_features)
    active : ndarray of int64, shape (n_active,)
    mask_w : ndarray, shape (n_active,)

    Returns
    -------
    sums : ndarray, shape (n_neurons, n_features)
    counts : ndarray, shape (n_neurons,)
    """
    X = np.ascontiguousarray(X, dtype=np.float64)
    if len(X) == 0:
        return np.zeros_like(W, dtype=np.float64), np.zeros(W.shape[0])
    with one_blas_thread():
        sums, counts, _ = epoch_sums(ScreenedSearch(X, active, mask_w), W, threads=1)
    return sums, counts
