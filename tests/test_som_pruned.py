"""The pruned batch pass: skipped neuron blocks never change a winner.

The same holds for the pruned search alone (:func:`vqtam.som.fused.epoch_winners`, the final
winner pass of ``VQTAM.fit``): its winners are the float64 direct ones in every case below.

:func:`vqtam.som.fused.epoch_sums` with ``blocks`` skips the blocks of lattice neighbours that its
bound proves hold no candidate of a tile of samples. Its counts must equal the bincount of the
float64 direct winners exactly and its sums the exhaustive pass's bit for bit (one thread), on
data where it skips much (smooth trajectories), nothing (uniform) and where the bound is tight
(near-ties, duplicated neurons, exact ties on a coarse grid).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from threadpoolctl import threadpool_limits

from vqtam.memory import delay_embed
from vqtam.som import _parallel, fused, kernels, make_lattice, pruned, train
from vqtam.som.reference import batch_train_reference
from vqtam.som.schedules import decay
from vqtam.som.screen import ScreenedSearch

pytestmark = pytest.mark.kernels


@pytest.fixture(autouse=True)
def always_prune(monkeypatch):
    monkeypatch.setattr(pruned, "PRUNE_BELOW", 2.0)  # never fall back to the exhaustive pass


@pytest.fixture(params=[1, 2], ids=["one thread", "two threads"])
def threads(request, monkeypatch):
    monkeypatch.setattr(_parallel, "n_workers", lambda: request.param)
    return request.param


def _direct_winners(W, X, active, mask_w):
    out = np.empty(len(X), dtype=np.int64)
    WTa = np.ascontiguousarray(W[:, active].T)
    kernels.winners_direct(WTa, np.ascontiguousarray(X[:, active]), mask_w, out, np.empty(len(X)))
    return out


def _smooth(n_rows, d=6, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 8.0 * np.pi, n_rows + 2)
    phase = rng.uniform(0.0, np.pi, d)
    y = 0.5 * np.sin(t[:, None] + phase) + 0.2 * np.sin(3.1 * t[:, None] + 2.0 * phase)
    x_in, x_out = delay_embed(y, memory=2)
    return np.ascontiguousarray(np.hstack([x_in, x_out])[:n_rows])


def _trained_map(X, shape, epochs=4):
    """Weights after a few epochs, so that lattice neighbours are close (blocks are tight)."""
    lat = make_lattice(shape, "rect")
    W0 = X[np.random.default_rng(1).integers(0, len(X), lat.n_neurons)].copy()
    with threadpool_limits(limits=1, user_api="blas"):
        W = batch_train_reference(
            W0, X, decay("exponential", 3.0, epochs, 0.5), lat.sq_distances,
            np.arange(X.shape[1]), np.ones(X.shape[1]), 0,
        )  # fmt: skip
    return W, lat


def _kept(search, W, blocks):
    _, V = search.weights32(W)
    vp, C, rho = pruned.prepare_blocks(search, W, *blocks)
    consts = pruned.bound_constants(search.X32.shape[1], search.active.size, V)
    perm, starts = blocks
    return pruned.kept_fraction(search.X32, search.U, V, starts, perm, vp, C, rho, *consts, 1)


def _check(X, W, lat, active, mask_w, threads):
    blocks = pruned.block_order(lat.positions)
    search = ScreenedSearch(X, active, mask_w)
    with threadpool_limits(limits=1, user_api="blas"):
        sums, counts, _ = fused.epoch_sums(search, W, blocks=blocks)
        want_sums, want_counts, _ = fused.epoch_sums(search, W)
    win = _direct_winners(W, X, active, mask_w)
    assert np.array_equal(counts, np.bincount(win, minlength=len(W)))
    # the search alone (VQTAM.fit's final pass): the same winners, written out
    with threadpool_limits(limits=1, user_api="blas"):
        pruned_win = fused.epoch_winners(search, W, blocks, np.full(len(X), -1, dtype=np.int64))
    assert np.array_equal(pruned_win, win)
    assert np.array_equal(counts, want_counts)
    if threads == 1:
        assert np.array_equal(sums, want_sums)
    else:
        np.testing.assert_allclose(sums, want_sums, rtol=1e-14, atol=1e-9)
    return _kept(search, W, blocks)


@pytest.mark.parametrize("seed", [0, 1])
def test_smooth_data_skip_most_blocks_with_the_same_winners(seed, threads):
    X = _smooth(3000, seed=seed)
    W, lat = _trained_map(X, (12, 12))
    kept = _check(X, W, lat, np.arange(18), np.ones(18), threads)
    assert kept < 0.75  # the pruning ran: without it this test would prove nothing


def test_uniform_data_skip_nothing_and_keep_the_winners(threads):
    X = np.random.default_rng(2).uniform(size=(2000, 18))
    W, lat = _trained_map(X, (8, 8), epochs=2)
    assert _check(X, W, lat, np.arange(12), np.linspace(0.5, 2.0, 12), threads) > 0.9


@pytest.mark.parametrize("data", ["near ties", "coarse", "offset", "duplicated"])
def test_tight_cases_keep_the_winners(data, threads):
    X = _smooth(2500, seed=3)
    W, lat = _trained_map(X, (6, 7))
    rng = np.random.default_rng(4)
    if data == "near ties":  # neurons 1e-9 from samples and from each other
        W[::2] = X[rng.integers(0, len(X), len(W[::2]))]
        W[1::2] = W[::2][: len(W[1::2])] + 1e-9
    if data == "coarse":
        X = np.round(X * 4.0) / 4.0
        W = np.round(W * 4.0) / 4.0  # many exact ties
    if data == "offset":
        X, W = X + 1e4, W + 1e4
    if data == "duplicated":
        W[7] = W[3]
        W[20] = W[21]
    _check(X, W, lat, np.arange(12), np.ones(12), threads)


@given(
    n_rows=st.integers(1, 600),
    rows=st.integers(2, 6),
    cols=st.integers(2, 6),
    levels=st.sampled_from([0, 2, 5]),
    seed=st.integers(0, 2**31 - 1),
)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_generated_maps_keep_the_winners(n_rows, rows, cols, levels, seed):
    rng = np.random.default_rng(seed)
    X = _smooth(n_rows, d=2, seed=seed % 1000)[:, : 2 + rng.integers(0, 5)]
    if levels:
        X = np.round(X * levels) / levels
    lat = make_lattice((rows, cols), "rect")
    W = X[rng.integers(0, n_rows, lat.n_neurons)].copy()
    active = np.arange(X.shape[1])
    search = ScreenedSearch(X, active, np.ones(active.size))
    with threadpool_limits(limits=1, user_api="blas"):
        _, counts, _ = fused.epoch_sums(search, W, blocks=pruned.block_order(lat.positions))
    win = _direct_winners(W, X, active, np.ones(active.size))
    assert np.array_equal(counts, np.bincount(win, minlength=len(W)))


def test_block_order_groups_lattice_cells():
    perm, starts = pruned.block_order(make_lattice((20, 20), "rect").positions)
    assert sorted(perm) == list(range(400)) and len(starts) == 26
    assert np.all(np.diff(starts) == 16)


def test_train_batch_with_pruning_is_bit_identical_to_the_reference(monkeypatch):
    monkeypatch.setattr(_parallel, "n_workers", lambda: 1)
    X = _smooth(2400, seed=5)
    lat = make_lattice((6, 6), "rect")
    W0 = X[np.random.default_rng(5).integers(0, len(X), lat.n_neurons)].copy()
    sigma = decay("exponential", 3.0, 6, 0.5)
    active, mask_w = np.arange(18), np.ones(18)
    got = train.train_batch(W0, X, sigma, lat, active, mask_w, "gaussian")
    with threadpool_limits(limits=1, user_api="blas"):
        want = batch_train_reference(W0, X, sigma, lat.sq_distances, active, mask_w, 0)
    assert np.array_equal(got, want)


def _kernel_kept_fraction(search, W, blocks, step):
    """The probe as the compiled bound counts it, tile by tile (the NumPy probe's oracle)."""
    _, V = search.weights32(W)
    perm, starts = blocks
    vp, C, rho = pruned.prepare_blocks(search, W, perm, starts)
    consts = pruned.bound_constants(search.X32.shape[1], search.active.size, V)
    n, N = len(perm), len(search.X32)
    scratch = (np.empty(vp.shape[1]), np.empty(len(starts) - 1), np.empty(n, np.int64))
    tot = tiles = 0
    for s in range(0, N, pruned.TILE_ROWS * step):
        e = min(N, s + pruned.TILE_ROWS)
        tot += pruned._tile_columns(
            search.X32, search.U, V, starts, perm, vp, C, rho, s, e, *scratch,
            np.empty(n, np.int64), *consts,
        )  # fmt: skip
        tiles += 1
    return tot / (tiles * n), (search.X32, search.U, V, starts, perm, vp, C, rho, *consts)


@pytest.mark.parametrize("data", ["smooth", "uniform", "near ties", "offset", "short tail"])
@pytest.mark.parametrize("step", [1, 3, 16])
def test_numpy_probe_counts_the_kernels_columns(data, step):
    X = _smooth(3001 if data == "short tail" else 3000, seed=6)
    if data == "uniform":
        X = np.random.default_rng(7).uniform(size=(3000, 18))
    W, lat = _trained_map(X, (9, 7))
    if data == "near ties":
        W[1::2] = W[::2][: len(W[1::2])] + 1e-9
    if data == "offset":
        X, W = X + 1e4, W + 1e4
    search = ScreenedSearch(X, np.arange(18), np.linspace(0.5, 2.0, 18))
    blocks = pruned.block_order(lat.positions)
    want, probe = _kernel_kept_fraction(search, W, blocks, step)
    assert pruned.kept_fraction(*probe, step) == want
    if data != "uniform" and step == 1:
        assert want < 0.9  # blocks were skipped: the bound's arithmetic was compared


def test_the_fit_final_pass_prunes_and_gives_the_exhaustive_statistics():
    """VQTAM.fit's quantization_error_ comes from the pruned search; it is the exhaustive one."""
    import vqtam
    from vqtam.som.train import find_winners

    X = _smooth(4000, seed=5)
    model = vqtam.VQTAM((10, 10), algorithm="batch", n_iter=5, neighborhood="gaussian",
                        sigma0=3.0, schedule="exponential", sigma_final=0.5,
                        init="sample", random_state=0).fit(X[:, :12], X[:, 12:])  # fmt: skip
    Xa = np.ascontiguousarray(X[:, :12])
    args = (model.weights_in_, Xa, np.arange(12), np.ones(12))
    win, d2 = find_winners(*args)
    pruned_win, pruned_d2 = find_winners(*args, model.lattice_)
    assert np.array_equal(pruned_win, win) and np.array_equal(pruned_d2, d2)
    assert model.quantization_error_ == float(np.mean(np.sqrt(d2)))
