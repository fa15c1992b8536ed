"""The fixed-order quintic and multi-segment trajectories against the toolbox's (issue 20)."""

import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("roboticstoolbox")
import roboticstoolbox as rtb

from vqtam.robot import get_eight
from vqtam.robot.paths.quintic import jtraj, mstraj

joints = st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6).map(np.array)


def _close(got, want, scale=1.0):
    return np.abs(got - want).max() <= 1e-12 * max(1.0, scale)


@settings(max_examples=60, deadline=None)
@given(joints, joints, joints, joints, st.integers(2, 400), st.floats(1e-4, 1e-2))
def test_jtraj_is_the_toolboxs_within_1e_12(q0, q1, v0, v1, n, dt):
    t = np.arange(n + 1) * dt
    want = rtb.jtraj(q0, q1, t, qd0=v0, qd1=v1)
    got = jtraj(q0, q1, t, v0, v1)
    assert np.array_equal(got.t, want.t)
    assert _close(got.q, want.q, np.abs(want.q).max())
    assert _close(got.qd, want.qd, np.abs(want.qd).max())
    assert _close(got.qdd, want.qdd, np.abs(want.qdd).max())


@pytest.mark.parametrize("n", [2, 7, 50])
def test_jtraj_with_a_sample_count_is_the_toolboxs(n):
    q0, q1 = np.zeros(6), np.linspace(-1, 1, 6)
    want, got = rtb.jtraj(q0, q1, n), jtraj(q0, q1, n)
    assert _close(got.q, want.q) and _close(got.qd, want.qd) and _close(got.qdd, want.qdd)


@pytest.mark.parametrize(("tacc", "tseg"), [(0.2, 1.0), (0.01, 0.05), (0.0, 0.3), (0.05, 0.25)])
def test_mstraj_is_the_toolboxs_within_1e_12(tacc, tseg):
    e = get_eight("vertical_gerono")
    want = rtb.mstraj(e.joints[1:], dt=1e-3, tacc=tacc, tsegment=[tseg] * 8, q0=e.joints[0])
    got = mstraj(e.joints[1:], 1e-3, tacc, [tseg] * 8, e.joints[0])
    assert got.q.shape == want.q.shape and np.array_equal(got.t, want.t)
    assert _close(got.q, want.q) and _close(got.qd, want.qd)
    assert _close(got.qdd, want.qdd, np.abs(want.qdd).max())


@pytest.mark.blas
def test_the_quintics_bits_are_the_same_on_every_machine():
    # elementwise IEEE arithmetic only: these bits do not depend on BLAS or the CPU (x86-64);
    # CI runs this under a second OpenBLAS kernel
    tr = jtraj(np.linspace(-1, 1, 6), np.linspace(2, -0.5, 6), np.arange(301) * 1e-3)
    digest = hashlib.sha256(np.concatenate([tr.q, tr.qd, tr.qdd]).tobytes()).hexdigest()
    assert digest[:16] == DIGEST


def test_mismatched_lengths_name_the_parameters():
    with pytest.raises(ValueError, match="q0 and qf"):
        jtraj(np.zeros(6), np.zeros(5), 10)
    with pytest.raises(ValueError, match="qd0 and qd1"):
        jtraj(np.zeros(6), np.zeros(6), 10, qd0=np.zeros(3))
    with pytest.raises(ValueError, match="tsegment"):
        mstraj(np.zeros((3, 6)), 1e-3, 0.1, [1.0, 1.0], np.zeros(6))


DIGEST = "b3f27a1b40b4834d"  # recorded once; the same under every OpenBLAS kernel
