"""Principal directions by fixed-order Jacobi against LAPACK's SVD (issue 20)."""

import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.som.principal import principal_directions


def _cloud(rng, m, d, spread=(5.0, 2.0, 0.5), noise=1e-4):
    a, b = rng.normal(size=(m, len(spread))) * spread, rng.normal(size=(len(spread), d))
    X = sum(a[:, k : k + 1] * b[k : k + 1, :] for k in range(len(spread)))  # not BLAS: fixed bits
    X = X + noise * rng.normal(size=(m, d))
    return X - X.mean(axis=0)


@pytest.mark.kernels
@settings(max_examples=40, deadline=None)
@given(st.integers(3, 60), st.integers(2, 100), st.integers(0, 2**32 - 1))
def test_the_subspace_and_its_size_are_lapacks(m, d, seed):
    D = _cloud(np.random.default_rng(seed), m, d)
    vt = principal_directions(D, 0.01)
    _, sv, want = np.linalg.svd(D, full_matrices=False)
    var = sv**2
    residual = 1.0 - np.cumsum(var) / var.sum()
    r = int(np.argmax(residual <= 0.01)) + 1
    assert vt.shape == (r, d)
    assert np.abs(vt @ vt.T - np.eye(r)).max() < 1e-10
    assert np.abs(vt.T @ vt - want[:r].T @ want[:r]).max() < 1e-10


@pytest.mark.kernels
def test_signs_are_fixed_and_one_line_gives_one_direction():
    t = np.linspace(-1, 1, 50)[:, None]
    D = t * np.array([[0.0, -3.0, 4.0]])
    vt = principal_directions(D - D.mean(axis=0), 0.01)
    assert vt.shape == (1, 3) and np.allclose(vt, [[0.0, -0.6, 0.8]], atol=1e-14)


@pytest.mark.blas
@pytest.mark.kernels
def test_the_bits_are_the_same_on_every_machine():
    rng = np.random.default_rng(3)
    out = [principal_directions(_cloud(rng, m, d), 0.01) for m, d in [(30, 96), (200, 12)]]
    digest = hashlib.sha256(np.concatenate([o.ravel() for o in out]).tobytes()).hexdigest()
    assert digest[:16] == DIGEST


DIGEST = "4eeaa955dab44818"  # the same under every OpenBLAS kernel, compiled or not
