"""The validated one-row path: the generic path's results and errors, in one compiled call."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from conftest import joint_space_eight
from vqtam import VQTAM, TrajectoryModel, delay_embed, fastpath

pytestmark = pytest.mark.kernels


@pytest.fixture(scope="module")
def dense():
    return joint_space_eight(n_states=61)


def _generic_next(model, h):
    est = model.estimator_
    x = np.ascontiguousarray(h[::-1].ravel())[None, :]
    return est._predict_checked(x)[0]


@pytest.mark.parametrize("output", ["winner", "llm", "ksom"])
@pytest.mark.parametrize("memory", [1, 2, 3])
def test_predict_next_equals_the_generic_path_bit_for_bit(dense, output, memory):
    model = TrajectoryModel(memory=memory, lag=1, output=output, n_iter=1500, random_state=memory)
    model.fit(dense, cyclic=True)
    rng = np.random.default_rng(memory)
    for t in range(0, 50, 7):
        h = dense[t : t + memory] + rng.normal(scale=0.02, size=(memory, dense.shape[1]))
        got = model.predict_next(h)
        assert np.array_equal(got, _generic_next(model, h))
        assert fastpath._ONE_ROW[id(model.estimator_)][1](h, memory) is not None  # fast path


def test_spaced_taps_take_the_generic_path_with_its_result(dense):
    model = TrajectoryModel(memory=2, lag=3, n_iter=800, random_state=0).fit(dense, cyclic=True)
    h = dense[5:9]  # (memory - 1) lag + 1 = 4 states
    est = model.estimator_
    want = est._predict_checked(np.concatenate([h[-1], h[0]])[None, :])[0]
    assert np.array_equal(model.predict_next(h), want)


def test_vqtam_predict_one_row_equals_many_rows_and_keeps_the_1d_target_shape():
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(300, 5))
    for y in (X[:, :2] ** 2, X[:, 0] ** 2):
        model = VQTAM(40, sigma0=8, n_iter=2000, random_state=0).fit(X, y)
        Q = rng.uniform(size=(20, 5))
        many = model.predict(Q)
        for i in range(20):
            one = model.predict(Q[i : i + 1])
            assert one.shape == many[i : i + 1].shape
            assert np.array_equal(one, many[i : i + 1])


def test_the_returned_prediction_is_owned(dense):
    model = TrajectoryModel(memory=2, random_state=0).fit(dense, cyclic=True)
    a = model.predict_next(dense[:2])
    b = model.predict_next(dense[20:22])
    assert not np.shares_memory(a, b) and not np.array_equal(a, b)


def _poke(h, i, value):
    h = h.copy()
    h.flat[i] = value
    return h


@pytest.mark.parametrize(
    "bad, error, match",
    [
        (lambda h: h[:1], ValueError, "shape"),  # too few rows
        (lambda h: np.vstack([h, h]), ValueError, "shape"),  # too many rows
        (lambda h: h[:, :3], ValueError, "shape"),  # too few columns
        (lambda h: _poke(h, 3, np.nan), ValueError, "finite"),
        (lambda h: _poke(h, 0, np.inf), ValueError, "finite"),
        (lambda h: h.reshape(3, 4), ValueError, "shape"),  # same size, other grouping
    ],
)
def test_bad_histories_raise_the_generic_errors(dense, bad, error, match):
    model = TrajectoryModel(memory=2, random_state=0).fit(dense, cyclic=True)
    with pytest.raises(error, match=match):
        model.predict_next(bad(np.ascontiguousarray(dense[:2])))


def test_other_types_and_dtypes_take_the_generic_path_with_the_same_result(dense):
    model = TrajectoryModel(memory=2, random_state=0).fit(dense, cyclic=True)
    h = dense[3:5]
    want = model.predict_next(h)
    for other in (h.tolist(), h[:, ::-1][:, ::-1]):  # the same values
        assert np.array_equal(model.predict_next(other), want)
    # other values (rounded through float32): the generic path's result on them, bit for bit
    # (not ``want``: the manifold projection moves with its input)
    rounded = h.astype(np.float32).astype(np.float64)
    assert np.array_equal(model.predict_next(rounded), _generic_next(model, rounded))
    f32 = h.astype(np.float32)
    assert np.allclose(model.predict_next(f32), want, atol=1e-6)


def test_predict_leaves_the_estimator_dict_unchanged_and_refit_rebuilds(dense):
    X, y = delay_embed(dense, 2, cyclic=True)
    model = VQTAM(30, n_iter=800, random_state=0).fit(X, y)
    before = dict(model.__dict__)
    first = model.predict(X[:1])
    assert model.__dict__.keys() == before.keys()
    assert all(model.__dict__[k] is before[k] for k in before)
    model.set_params(random_state=5, n_iter=300).fit(X[::-1], y[::-1] + 1.0)  # other map
    assert np.array_equal(model.predict(X[:1]), model._predict_checked(X[:1]))
    assert not np.array_equal(model.predict(X[:1]), first)


def test_the_cache_entry_dies_with_the_model(dense):
    model = TrajectoryModel(memory=2, n_iter=300, random_state=0).fit(dense, cyclic=True)
    model.predict_next(dense[:2])
    key = id(model.estimator_)
    assert key in fastpath._ONE_ROW
    del model
    gc.collect()
    assert key not in fastpath._ONE_ROW


def test_an_unfitted_model_still_says_so():
    with pytest.raises(Exception, match="not fitted|fit"):
        TrajectoryModel(memory=2).predict_next(np.zeros((2, 3)))
    with pytest.raises(Exception, match="not fitted|fit"):
        VQTAM(10).predict(np.zeros((1, 3)))
