"""The final statistics pass of a batch fit (issue 18): the same winners and distances as the
plain search, with the training's prepared search reused only when it searched the same thing."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vqtam
from vqtam.som import make_lattice, train
from vqtam.som.init import initialize
from vqtam.som.schedules import decay

pytestmark = pytest.mark.kernels

# As plain Python (CI's pass with the JIT off) each example takes seconds: fewer of them.
_EXAMPLES = 3 if os.environ.get("NUMBA_DISABLE_JIT") == "1" else 10


def _data(n: int, seed: int, smooth: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if not smooth:
        return rng.normal(size=(n, 9))
    t = np.linspace(0.0, 12.0 * np.pi, n + 2)
    y = np.sin(t[:, None] + rng.uniform(0, np.pi, 3))
    return np.ascontiguousarray(np.hstack(vqtam.delay_embed(y, memory=2))[:n])


@settings(max_examples=_EXAMPLES, deadline=None)
@given(
    n=st.sampled_from([40, 2100, 3000]),
    shape=st.sampled_from([(6, 5), (16, 16)]),
    seed=st.integers(0, 10_000),
    smooth=st.booleans(),
    metric=st.sampled_from(["same", "inputs", "weighted"]),
)
def test_final_winners_equal_the_plain_search(n, shape, seed, smooth, metric):
    """Oracle: find_winners on the copied active columns (its own tests tie it to the float64
    direct search); winners and distances identical, bit for bit, on every path."""
    X = _data(n, seed, smooth)
    lattice = make_lattice(shape, "rect")
    W0 = initialize(X, lattice, "sample", np.random.default_rng(seed))
    sigma = decay("exponential", 3.0, 4, 0.5, name="sigma0")
    train_active = np.arange(6) if metric == "same" else np.arange(9)
    W, prepared = train.batch_epochs(
        W0, X, sigma, lattice, train_active, np.ones(train_active.size), "gaussian"
    )
    active = np.arange(6)
    mask_w = np.linspace(0.5, 2.0, 6) if metric == "weighted" else np.ones(6)
    got = train.final_winners(W, X, active, mask_w, lattice, prepared)
    want = train.find_winners(W, np.ascontiguousarray(X[:, active]), active, mask_w)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


def test_the_search_is_reused_only_for_the_same_samples_and_metric(monkeypatch):
    X = _data(2100, 1, smooth=True)
    lattice = make_lattice((16, 16), "rect")  # large enough for the screened search
    W0 = initialize(X, lattice, "sample", np.random.default_rng(0))
    sigma = decay("exponential", 3.0, 2, 0.5, name="sigma0")
    active, ones = np.arange(6), np.ones(6)
    W, prepared = train.batch_epochs(W0, X, sigma, lattice, active, ones, "gaussian")
    built = []
    real = train.ScreenedSearch

    def counting(*args):
        built.append(args)
        return real(*args)

    monkeypatch.setattr(train, "ScreenedSearch", counting)
    train.final_winners(W, X, active, ones, lattice, prepared)
    assert built == []  # the training's search: the same array, columns and weights
    train.final_winners(W, X, active, 2.0 * ones, lattice, prepared)  # other weights
    train.final_winners(W, X, np.arange(5), np.ones(5), lattice, prepared)  # other columns
    train.final_winners(W, X.copy(), active, ones, lattice, prepared)  # other samples
    assert len(built) == 3


@pytest.mark.parametrize("winner_mask", [None, "all"])
def test_a_batch_fit_reports_the_plain_quantization_error(winner_mask):
    """quantization_error_ is the mean distance of x_in to its winner's input part (eq. 6) on
    the final map, whichever path found it."""
    X = _data(3000, 3, smooth=True)
    mask = None if winner_mask is None else np.ones(X.shape[1])
    m = vqtam.VQTAM((6, 6), algorithm="batch", n_iter=5, sigma0=3.0, winner_mask=mask)
    m.fit(X[:, :6], X[:, 6:])
    _, d2 = train.find_winners(
        m.weights_in_, np.ascontiguousarray(X[:, :6]), np.arange(6), np.ones(6)
    )
    assert m.quantization_error_ == float(np.mean(np.sqrt(d2)))


def test_one_blas_thread_limits_numpys_and_scipys_blas_whatever_was_imported_first():
    """numba's np.dot calls SciPy's BLAS, ``@`` NumPy's: every BLAS loaded must be limited,
    also when the controller is made before anything imported SciPy (a fresh interpreter)."""
    code = (
        "import numpy\n"
        "from vqtam.som._parallel import one_blas_thread\n"
        "with one_blas_thread():\n"
        "    from threadpoolctl import threadpool_info\n"
        "    import scipy.linalg\n"
        "    blas = [i for i in threadpool_info() if i['user_api'] == 'blas']\n"
        "print(len(blas), max(i['num_threads'] for i in blas))\n"
    )
    env = dict(os.environ, OPENBLAS_NUM_THREADS="2")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    # one library or two (NumPy's and SciPy's are one file in some wheel sets: the floors')
    assert int(out[0]) >= 1 and int(out[1]) == 1, out


@pytest.mark.parametrize("where", ["X", "y"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e200])
def test_a_fit_on_bad_values_names_the_array_and_changes_nothing(where, bad):
    """The values are checked on the joined copy; a refused fit leaves a fitted model as it
    was (n_features_in_ included) and names X or y and the first bad value."""
    rng = np.random.default_rng(0)
    m = vqtam.VQTAM(8, n_iter=50).fit(rng.normal(size=(30, 3)), rng.normal(size=(30, 2)))
    before = (m.n_features_in_, m.weights_in_.copy())
    X, y = rng.normal(size=(40, 5)), rng.normal(size=(40, 2))
    (X if where == "X" else y)[7, 1] = bad
    with pytest.raises(ValueError, match=rf"^{where} must contain .* at index \(7, 1\)"):
        m.fit(X[:, ::1], y)
    assert m.n_features_in_ == before[0] == 3
    np.testing.assert_array_equal(m.weights_in_, before[1])
