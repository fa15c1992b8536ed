"""The nearest-state-successor rule, and our CTH measured against it."""

import numpy as np

from vqtam.study.experiments.cth_rule import agreement_unit, nearest_state_successor


def _eight():
    t = np.linspace(0.0, 2.0 * np.pi, 9)
    e = np.zeros((9, 6))
    e[:, 0], e[:, 1] = 0.5 * np.sin(t), 0.5 * np.sin(t) * np.cos(t)
    e[[4, 8]] = e[0]  # the crossing at states 0 and 4
    return e


def test_the_rule_answers_the_successor_of_the_nearest_state():
    e = _eight()
    noisy = e[1:3] + 0.01  # window (1, 2), slightly off
    assert np.array_equal(nearest_state_successor(noisy, e), e[3])


def test_at_the_crossing_the_predecessor_breaks_the_tie():
    e = _eight()
    assert np.array_equal(nearest_state_successor(e[[3, 4]], e), e[5])  # came from lobe 1
    assert np.array_equal(nearest_state_successor(e[[7, 0]], e), e[1])  # came from lobe 2
    # memory 1: an exact tie, the first pass
    assert np.array_equal(nearest_state_successor(e[[4]], e), e[1])


def test_our_cth_is_the_rule_on_noisy_inputs_and_the_table_is_not():
    rows = agreement_unit(0, n_per_level=10, variances_deg2=(4.0, 400.0))
    assert [r["variance_deg2"] for r in rows] == [4.0, 400.0]
    assert all(r["agree"] == r["n"] == 10 for r in rows)
    # the look-up table compares whole windows: at 400 deg^2 some of its answers differ
    assert rows[-1]["agree_table"] < rows[-1]["n"]
