"""The dynamic plant's fixed-order linear solve (issue 20)."""

import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.robot.plants.small_solve import solve_small


@pytest.mark.kernels
@settings(max_examples=80, deadline=None)
@given(st.integers(1, 8), st.integers(0, 2**32 - 1))
def test_solves_like_lapack_on_well_conditioned_systems(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) + n * np.eye(n)
    b = rng.normal(size=n)
    x = solve_small(A, b)
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-12)
    assert np.abs(A @ x - b).max() < 1e-12 * max(1.0, np.abs(b).max()) * n


@pytest.mark.kernels
def test_pivots_on_a_zero_diagonal():
    A = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert np.array_equal(solve_small(A, np.array([2.0, 3.0])), [3.0, 2.0])


@pytest.mark.kernels
def test_a_singular_matrix_raises_like_numpy():
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        solve_small(np.ones((3, 3)), np.ones(3))


@pytest.mark.kernels
def test_the_inputs_are_left_alone():
    A, b = np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([1.0, 2.0])
    A0, b0 = A.copy(), b.copy()
    solve_small(A, b)
    assert np.array_equal(A, A0) and np.array_equal(b, b0)


@pytest.mark.blas
@pytest.mark.kernels
def test_the_bits_are_the_same_on_every_machine():
    # compiled without fastmath (no reassociation, no FMA contraction) and as plain Python
    # alike; CI runs this under a second OpenBLAS kernel and with NUMBA_DISABLE_JIT=1
    rng = np.random.default_rng(7)
    xs = []
    for _ in range(50):
        A = rng.normal(size=(6, 6))
        xs.append(solve_small(A + 6.0 * np.eye(6), rng.normal(size=6)))
    assert hashlib.sha256(np.concatenate(xs).tobytes()).hexdigest()[:16] == DIGEST


DIGEST = "5b7b511b1072b409"  # recorded once; the same under every kernel, compiled or not
