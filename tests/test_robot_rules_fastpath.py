"""The frozen-measurement rule's early return (every joint changed) keeps its state and verdicts.

Issue 16's tick budget: the rule returns at once when no joint is still. Generated reading
sequences (each joint still or moving at each reading, setpoints moving or not) give the same
stops, counts and reference setpoints as the rule's full formula.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.robot import KinematicPuma, Supervisor


class _Model:
    memory = 1


def reference(sup, q):
    """The full formula of the rule (no early return): (stop joint or -1, count, ref)."""
    still = np.abs(q - sup._last_q) <= sup.frozen_tol
    count = np.where(still, sup._frozen_count + 1, 0)
    ref = np.where(still, sup._frozen_ref, sup._last_setpoint)
    moved = np.abs(sup._last_setpoint - ref)
    bad = np.flatnonzero((count >= sup.frozen_readings) & (moved > sup.frozen_motion))
    return (int(bad[0]) if bad.size else -1), count, ref


@given(
    steps=st.lists(
        st.tuples(
            st.one_of(  # which joints' readings move (all of them: the early return)
                st.just([True] * 6), st.lists(st.booleans(), min_size=6, max_size=6)
            ),
            st.booleans(),  # whether the setpoint moves
        ),
        min_size=1,
        max_size=12,
    ),
    readings=st.integers(1, 3),
)
@settings(max_examples=60, deadline=None)
def test_the_frozen_rule_matches_its_full_formula(steps, readings):
    sup = Supervisor(obstacles=(), frozen_readings=readings, self_collision=False)
    q0 = np.zeros(6)
    sup.reset(KinematicPuma(0.0), _Model(), q0, 0.0)
    sup._last_q, sup._frozen_ref = q0.copy(), q0.copy()
    q, sp = q0.copy(), q0.copy()
    for moving, commanded in steps:
        if commanded:
            sp = sp + np.deg2rad(1.0)
        sup._last_setpoint = sp
        q = q + np.where(moving, 1e-3, 0.0)
        want, count, ref = reference(sup, q)
        stop = sup._frozen(q)
        assert (stop is not None) == (want >= 0)
        if stop is not None:
            assert f"joint {want + 1} " in stop.message
            return
        assert np.array_equal(sup._frozen_count, count)
        assert np.array_equal(sup._frozen_ref, ref)
        sup._last_q = q
