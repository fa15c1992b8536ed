"""Scores of a control-rate reproduction: delay-aligned NRMSE, via states in order."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam import nrmse
from vqtam.robot import ReproductionLog, get_eight
from vqtam.robot.loop.dense import dense_eight
from vqtam.robot.loop.dense_score import passages, score_dense, states_in_order

DT = 1e-3


def fake_log(measured, start):
    n = len(measured)
    nan = np.full(6, np.nan)
    zeros = np.zeros(n)
    return ReproductionLog(
        setpoints=measured.copy(),
        measured=measured,
        timestamps=(np.arange(n) + 1) * DT,
        step_time=zeros,
        model_time=zeros,
        supervisor_time=zeros,
        plant_time=zeros,
        ee_positions=np.full((n, 3), np.nan),
        initial_history=start[None, :],
        stop_reason="completed",
        stop_message="",
        stop_step=n,
        held_setpoint=nan,
        rejected_setpoint=nan,
        rejected_measurement=nan,
        meta={"dt": DT},
    )


@pytest.fixture(scope="module")
def eight():
    return get_eight("horizontal_bernoulli")


@pytest.fixture(scope="module")
def desired(eight):
    return dense_eight(eight, DT, 0.05, "jtraj")  # (401, 6), state k at sample 50 k


def laps(desired, n):
    period = len(desired) - 1
    return desired[(1 + np.arange(n * period)) % period]


@settings(max_examples=20, deadline=None)
@given(st.integers(-40, 40))
def test_a_delayed_copy_scores_zero_at_its_delay(desired, eight, lag):
    ideal = laps(desired, 2)
    period = len(desired) - 1
    shifted = desired[(1 + np.arange(len(ideal)) - lag) % period]  # measured k = desired k - lag
    score = score_dense(fake_log(shifted, desired[0]), desired, eight.cycle)
    assert score.delay == pytest.approx(lag * DT)
    assert score.nrmse == pytest.approx(0.0, abs=1e-12)
    assert score.max_deviation == pytest.approx(0.0, abs=1e-12)
    if lag:
        assert score.nrmse_undelayed > 0


def test_nrmse_is_eq14_at_zero_delay(desired, eight):
    rng = np.random.default_rng(0)
    ideal = laps(desired, 1)
    noisy = ideal + rng.normal(0, np.deg2rad(0.3), ideal.shape)
    score = score_dense(fake_log(noisy, desired[0]), desired, eight.cycle, max_delay=0.0)
    assert score.nrmse == pytest.approx(nrmse(ideal, noisy)) == score.nrmse_undelayed
    assert score.delay == 0.0
    assert score.max_deviation == pytest.approx(np.abs(noisy - ideal).max())


def test_going_round_counts_every_state_in_order(desired, eight):
    for n in (1, 2, 3):
        path = np.vstack([desired[:1], laps(desired, n)])
        assert states_in_order(path, eight.cycle) == 8 * n
    score = score_dense(fake_log(laps(desired, 2), desired[0]), desired, eight.cycle)
    assert score.states_in_order == 16 and score.went_round and score.n_states == 8


def test_the_wrong_lobe_at_the_crossing_ends_the_count(desired, eight):
    # lobe 1 (states 1-3), back at the crossing (state 4), then lobe 1 again
    first_half = desired[: 200 + 1]
    path = np.vstack([first_half, desired[1:201]])
    assert states_in_order(path, eight.cycle) == 4


def test_turning_back_and_stalling_count_what_was_reached(desired, eight):
    back = np.vstack([desired[:126], desired[125::-1]])  # to state 2 and back to state 0
    assert states_in_order(back, eight.cycle) == 2
    stall = np.repeat(desired[:1], 500, axis=0)
    assert states_in_order(stall, eight.cycle) == 0
    score = score_dense(fake_log(stall, desired[0]), desired, eight.cycle)
    assert not score.went_round and np.rad2deg(score.nrmse) > 5


def test_passages_of_a_jtraj_path_are_its_states_and_mstraj_cuts_corners(eight):
    q = dense_eight(eight, DT, 0.05, "jtraj")
    assert np.allclose(passages(q, eight.cycle), eight.cycle)
    m = dense_eight(eight, DT, 0.05, "mstraj")
    p = passages(m, eight.cycle)
    gap = np.rad2deg(np.linalg.norm(p - eight.cycle, axis=1))
    assert gap.max() < 3.0 and gap[[1, 2, 3, 5, 6, 7]].min() > 0.1  # corners, not the states
    assert states_in_order(np.vstack([m, m[1:]]), eight.cycle, targets=p) == 16
    assert states_in_order(np.vstack([m, m[1:]]), p) < 16  # the crossing's two passages differ


def test_empty_log_scores_nan(desired, eight):
    log = fake_log(np.empty((0, 6)), desired[0])
    score = score_dense(log, desired, eight.cycle)
    assert np.isnan(score.nrmse) and score.states_in_order == 0 and not score.went_round


def test_bad_input(desired, eight):
    with pytest.raises(ValueError, match="states must have 6 columns"):
        states_in_order(desired, np.zeros((8, 5)))
    with pytest.raises(ValueError, match="tol must be a finite number"):
        states_in_order(desired, eight.cycle, tol=0.0)
    with pytest.raises(ValueError, match="targets must have the shape of states"):
        states_in_order(desired, eight.cycle, targets=eight.cycle[:4])
    with pytest.raises(ValueError, match="max_delay must be a finite number"):
        score_dense(fake_log(laps(desired, 1), desired[0]), desired, eight.cycle, max_delay=-1)
