"""Training drivers: order of presentation, schedules and the call into the kernels.

These functions glue :mod:`~vqtam.som.schedules`, :mod:`~vqtam.som.lattice` and
:mod:`~vqtam.som.kernels` together; :class:`vqtam.VQTAM` calls them and owns the validation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import kernels
from ._parallel import one_blas_thread, run_rows
from .fused import epoch_sums, epoch_winners
from .lattice import Lattice
from .neighborhood import NEIGHBORHOODS, bubble, gaussian, neighborhood_code
from .pruned import block_order
from .screen import ScreenedSearch

__all__ = [
    "ORDERS",
    "BatchSearch",
    "batch_epochs",
    "batch_update",
    "final_winners",
    "find_winners",
    "train_batch",
    "train_online",
    "training_order",
]

#: Orders of presentation for online training.
ORDERS = ("random", "cyclic")


def training_order(
    n_samples: int, n_iter: int, order: str, rng: np.random.Generator | None
) -> np.ndarray:
    """Index of the training vector presented at each of the T iterations.

    ``"random"``: successive random permutations of the samples (every vector is seen once per
    epoch, in a new order each epoch); ``"cyclic"``: 0, 1, ..., n_samples - 1, 0, 1, ...
    """
    n_epochs = -(-n_iter // n_samples)
    if order == "cyclic":
        idx = np.tile(np.arange(n_samples, dtype=np.int64), n_epochs)
    else:
        idx = rng.permuted(np.tile(np.arange(n_samples, dtype=np.int64), (n_epochs, 1)), axis=1)
        idx = idx.ravel()
    return np.ascontiguousarray(idx[:n_iter])


def train_online(
    W: np.ndarray,
    X: np.ndarray,
    order: np.ndarray,
    eta: np.ndarray,
    sigma: np.ndarray,
    lattice: Lattice,
    active: np.ndarray,
    mask_w: np.ndarray,
    neighborhood: str,
) -> np.ndarray:
    """Online training (eqs. 6-8) with the compiled kernel; returns new weights.

    Parameters
    ----------
    W : ndarray, shape (n_neurons, n_features)
    X : ndarray, shape (n_samples, n_features)
    order : ndarray of int64, shape (T,)
    eta, sigma : ndarray, shape (T,)
    lattice : Lattice
    active : ndarray of int64
        Features of the winner search.
    mask_w : ndarray
        Their weights.
    neighborhood : {"gaussian", "bubble"}
    """
    WT = np.array(W.T, dtype=np.float64, order="C")  # a copy, also when W has one column
    kernels.online_train(
        WT,
        np.ascontiguousarray(X, dtype=np.float64),
        np.ascontiguousarray(order, dtype=np.int64),
        np.ascontiguousarray(eta, dtype=np.float64),
        np.ascontiguousarray(sigma, dtype=np.float64),
        np.ascontiguousarray(lattice.sq_distances),
        np.ascontiguousarray(active, dtype=np.int64),
        np.ascontiguousarray(mask_w, dtype=np.float64),
        neighborhood_code(neighborhood),
    )
    return np.ascontiguousarray(WT.T)


# Inputs with at least this many rows and neurons x active features go through the float32
# screen of ScreenedSearch (same winners and distances, ~4x faster for 20 x 20 neurons).
_SCREEN_MIN_ROWS = 2048
_SCREEN_MIN_WORK = 1024


def find_winners(
    W: np.ndarray,
    Xa: np.ndarray,
    active: np.ndarray,
    mask_w: np.ndarray,
    lattice: Lattice | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Winners of the rows of ``Xa`` (already restricted to the active features), eq. 6.

    Large inputs use :class:`~vqtam.som.screen.ScreenedSearch`, whose winners are identical;
    the distances are then computed in the same direct form, so the result does not depend on
    the path. With the map's ``lattice`` the search skips the blocks of lattice neighbours
    that provably hold no candidate, as a batch epoch does (:func:`vqtam.som.fused.
    epoch_winners`; the same winners): on a trained map and samples along a trajectory most
    blocks are skipped (``VQTAM.fit``'s final pass for ``quantization_error_``).

    Returns
    -------
    winners : ndarray of int64, shape (n_samples,)
    sq_dist : ndarray, shape (n_samples,)
        Weighted squared distance of each row to its winner.
    """
    Wa = np.ascontiguousarray(W[:, active], dtype=np.float64)
    Xa = np.ascontiguousarray(Xa, dtype=np.float64)
    mask_w = np.ascontiguousarray(mask_w, dtype=np.float64)
    out = np.empty(len(Xa), dtype=np.int64)
    dist = np.empty(len(Xa))
    if len(Xa) >= _SCREEN_MIN_ROWS and Wa.size >= _SCREEN_MIN_WORK:
        blocks = None if lattice is None else block_order(lattice.positions)
        every = np.arange(Wa.shape[1])
        with one_blas_thread():
            epoch_winners(ScreenedSearch(Xa, every, mask_w), Wa, blocks, out)
        run_rows(kernels.winner_sq_dist, len(Xa), Wa, Xa, every, mask_w, out, dist)
    else:
        WTa = np.ascontiguousarray(Wa.T)
        run_rows(kernels.winners_rows, len(Xa), WTa, Xa, mask_w, out, dist)
    return out, dist


def _h_matrix(lat_sq: np.ndarray, sigma: float, neighborhood: str) -> np.ndarray:
    fn = gaussian if neighborhood == "gaussian" else bubble
    return fn(lat_sq, sigma)


class BatchSearch(NamedTuple):
    """The prepared winner search of a batch run, kept for a final pass on the same samples.

    Attributes
    ----------
    search : ScreenedSearch
        The samples in the screen's float32 form, prepared once for all epochs.
    blocks : (perm, starts)
        :func:`~vqtam.som.pruned.block_order` of the lattice.
    """

    search: ScreenedSearch
    blocks: tuple[np.ndarray, np.ndarray]


def train_batch(
    W: np.ndarray,
    X: np.ndarray,
    sigma: np.ndarray,
    lattice: Lattice,
    active: np.ndarray,
    mask_w: np.ndarray,
    neighborhood: str,
) -> np.ndarray:
    """Batch SOM, one full pass per entry of ``sigma``; returns new weights.

    Each epoch finds every winner (eq. 6; :class:`~vqtam.som.screen.ScreenedSearch`, a float32
    GEMM screen whose winners are exactly those of the float64 direct difference form) and
    accumulates the per-neuron sums S_j and counts C_j in the same pass
    (:func:`~vqtam.som.fused.epoch_sums`; blocks of 4 x 4 lattice neighbours that provably hold
    no candidate of a tile of samples are skipped, :mod:`~vqtam.som.pruned`), then sets
    w_i = sum_j h(j, i) S_j / sum_j h(j, i) C_j. A neuron that receives no weight keeps its
    vector. ``NEIGHBORHOODS`` apply unchanged; there is no learning rate.

    BLAS runs on one thread throughout: the search runs one block loop per numba thread, and
    OpenBLAS threads woken by the small neighbourhood products would keep spinning and take the
    cores from it (measured: 5x slower). With one thread (``NUMBA_NUM_THREADS=1``) the weights
    are bit-identical to :func:`~vqtam.som.reference.batch_train_reference` run with one BLAS
    thread; with p threads the sums add p partial sums (the winners are the same), within
    about 1e-13 of it.
    """
    return batch_epochs(W, X, sigma, lattice, active, mask_w, neighborhood)[0]


def batch_epochs(
    W: np.ndarray,
    X: np.ndarray,
    sigma: np.ndarray,
    lattice: Lattice,
    active: np.ndarray,
    mask_w: np.ndarray,
    neighborhood: str,
) -> tuple[np.ndarray, BatchSearch]:
    """:func:`train_batch`, also returning its prepared search for :func:`final_winners`.

    Returns
    -------
    W : ndarray, shape (n_neurons, n_features)
        The trained weights.
    prepared : BatchSearch
        The search the epochs used (samples ``X`` as given, features ``active``).
    """
    if neighborhood not in NEIGHBORHOODS:
        raise ValueError(
            f"neighborhood must be one of {list(NEIGHBORHOODS)}, got {neighborhood!r}"
        )
    W = np.array(W, dtype=np.float64, copy=True)
    X = np.ascontiguousarray(X, dtype=np.float64)
    search = ScreenedSearch(X, active, mask_w)
    blocks = block_order(lattice.positions)
    with one_blas_thread():
        for s in sigma:
            sums, counts, _ = epoch_sums(search, W, blocks=blocks)
            W = batch_update(W, sums, counts, lattice, float(s), neighborhood)
    return W, BatchSearch(search, blocks)


def final_winners(
    W: np.ndarray,
    X: np.ndarray,
    active: np.ndarray,
    mask_w: np.ndarray,
    lattice: Lattice,
    prepared: BatchSearch | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Winners (eq. 6) and squared distances of the samples a batch run trained on, against
    its final weights: the statistics pass of ``VQTAM.fit`` (``quantization_error_``).

    The same winners and distances as :func:`find_winners` on ``X[:, active]``, without its
    copies. When ``prepared`` (from :func:`batch_epochs`) searched the same samples on the same
    features and weights (the paper's VQTAM: the winner on x_in alone in training and in
    prediction, eq. 6), its float32 samples, norms and pruning probe are reused; otherwise a
    search of the ``active`` columns is prepared in place. Issue 18: ``VQTAM.fit(algorithm=
    "batch")`` within 1.15x of :func:`train_batch`.

    Parameters
    ----------
    W : ndarray, shape (n_neurons, n_features)
        Final weights, columns as in ``X``.
    X : ndarray, shape (n_samples, n_features)
        The samples, C-contiguous float64 (e.g. the joined [x_in, x_out] of the fit).
    active : ndarray of int64, shape (n_active,)
        Columns of the winner search.
    mask_w : ndarray, shape (n_active,)
        Their weights (> 0).
    lattice : Lattice
    prepared : BatchSearch, optional

    Returns
    -------
    winners : ndarray of int64, shape (n_samples,)
    sq_dist : ndarray, shape (n_samples,)
    """
    active = np.ascontiguousarray(active, dtype=np.int64)
    mask_w = np.ascontiguousarray(mask_w, dtype=np.float64)
    if len(X) < _SCREEN_MIN_ROWS or W.shape[0] * active.size < _SCREEN_MIN_WORK:
        return find_winners(W, X[:, active], active, mask_w, lattice)
    X = np.ascontiguousarray(X, dtype=np.float64)
    W = np.ascontiguousarray(W, dtype=np.float64)
    search = prepared.search if prepared is not None else None
    same = (
        search is not None
        and search.X is X
        and np.array_equal(search.active, active)
        and np.array_equal(search.mask_w, mask_w)
    )
    if not same:
        search = ScreenedSearch(X, active, mask_w)
    blocks = prepared.blocks if prepared is not None else block_order(lattice.positions)
    out = np.empty(len(X), dtype=np.int64)
    dist = np.empty(len(X))
    with one_blas_thread():
        epoch_winners(search, W, blocks, out)
    run_rows(kernels.winner_sq_dist, len(X), W, X, active, mask_w, out, dist)
    return out, dist


def batch_update(
    W: np.ndarray,
    sums: np.ndarray,
    counts: np.ndarray,
    lattice: Lattice,
    sigma: float,
    neighborhood: str,
) -> np.ndarray:
    """New weights w_i = sum_j h(j, i) S_j / sum_j h(j, i) C_j of one batch epoch.

    Parameters
    ----------
    W : ndarray, shape (n_neurons, n_features)
        Current weights; a neuron whose denominator is zero keeps its vector.
    sums : ndarray, shape (n_neurons, n_features)
        S_j, the sum of the samples neuron j wins.
    counts : ndarray, shape (n_neurons,)
        C_j, their number.
    lattice : Lattice
    sigma : float
        Neighbourhood width of the epoch, lattice units.
    neighborhood : {"gaussian", "bubble"}

    Returns
    -------
    ndarray, shape (n_neurons, n_features)
    """
    H = _h_matrix(lattice.sq_distances, sigma, neighborhood)
    den = H.T @ counts
    num = H.T @ sums
    ok = den > 0
    W = np.array(W, dtype=np.float64, copy=True)
    W[ok] = num[ok] / den[ok, None]
    return W
