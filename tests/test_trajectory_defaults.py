"""Defaults that fit the data, the paper preset, and the sizing hint of the novelty stop."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from conftest import joint_space_eight
from vqtam import TrajectoryModel, crossing_curve, nrmse
from vqtam.sizing import PAPER, MapSizeWarning, data_sizes, map_size_problem, sizing_hint


def rollout_error_deg(model, q, label=None):
    """NRMSE (eq. 14, deg) of one lap from the first window of a closed trajectory."""
    states = q[:-1]
    start = model.start_histories_[0 if label is None else label]
    path = model.rollout(start, len(states), label=label)
    return float(np.rad2deg(nrmse(np.roll(states, -1, axis=0), path)))


def test_data_sizes_follow_the_guide_at_their_bounds():
    assert data_sizes(41) == {"n_neurons": 123, "sigma0": 5.0, "n_iter": 12300}  # 3 per state
    assert data_sizes(3)["n_neurons"] == 10  # the smallest chain
    assert data_sizes(5000)["n_neurons"] == 2000  # the largest
    assert data_sizes(41, n_neurons=8)["sigma0"] == 2.0  # a quarter of a small given map
    assert data_sizes(41, n_neurons=(6, 40))["sigma0"] == 5.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_41_state_demonstration_with_nothing_else(seed):
    q = joint_space_eight(n_states=42)
    model = TrajectoryModel(random_state=seed).fit(q, cyclic=True)
    assert model.estimator_.lattice_.n_neurons == 123 and model.lag_ == 1
    assert rollout_error_deg(model, q) < 0.5
    # the paper's map, sized for 8 states, does not reproduce it
    assert rollout_error_deg(TrajectoryModel.paper(random_state=seed).fit(q, cyclic=True), q) > 5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_28_state_handwritten_eight_with_nothing_else(seed):
    rng = np.random.default_rng(seed)
    q = crossing_curve("gerono", 28, n_dims=2, amplitude_deg=20.0, random_state=seed)
    q[:-1] += np.deg2rad(rng.normal(0.0, 0.8, q[:-1].shape))  # an unsteady hand
    q[-1] = q[0]
    assert rollout_error_deg(TrajectoryModel(random_state=seed).fit(q, cyclic=True), q) < 0.5
    # the same as an open stroke
    m = TrajectoryModel(random_state=seed).fit(q[:-1])
    path = m.rollout(m.start_histories_[0], len(q) - 1 - m.n_history_)
    assert np.rad2deg(nrmse(q[m.n_history_ : -1], path)) < 0.5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_several_eights_sharing_their_crossing_in_one_map(seed):
    offset = np.random.default_rng(seed).uniform(-30.0, 30.0, 6)
    shapes = ["gerono", "bernoulli", "gerono", "lissajous"]
    eights = [
        crossing_curve(s, 9 + 4 * i, offset_deg=offset, random_state=10 * seed + i)
        for i, s in enumerate(shapes)
    ]
    # they share their centre, the crossing of these curves (sampled near it)
    centre = np.deg2rad(offset)
    for e in eights:
        step = np.linalg.norm(np.diff(e, axis=0), axis=1).max()
        assert np.linalg.norm(e - centre, axis=1).min() <= step
    model = TrajectoryModel(context="label", random_state=seed).fit(eights, cyclic=True)
    for label, e in enumerate(eights):
        assert rollout_error_deg(model, e, label) < 0.5


def test_the_paper_preset_is_the_papers_configuration(eight):
    m = TrajectoryModel.paper(random_state=0).fit(eight, cyclic=True)
    assert {k: m.vqtam_params_[k] for k in PAPER} == PAPER and m.lag_ == 1
    assert m.get_params()["preset"] == "paper"
    # given parameters win over the preset
    m = TrajectoryModel.paper(n_neurons=30, random_state=0).fit(eight, cyclic=True)
    assert m.estimator_.lattice_.n_neurons == 30 and m.vqtam_params_["sigma0"] == 25.0
    with pytest.raises(ValueError, match="preset must be one of 'data', 'paper'"):
        TrajectoryModel(preset="fast").fit(eight, cyclic=True)


def test_the_study_fits_vqtam_with_the_paper_preset(eight):
    from vqtam.study import PAPER_MODEL
    from vqtam.study.runner.protocol import fit_method

    m = fit_method("VQTAM", eight, dict(PAPER_MODEL), 0)
    assert m.preset == "paper" and m.lag_ == 1
    ref = TrajectoryModel(**PAPER_MODEL, lag=1, random_state=0).fit(eight, cyclic=True)
    assert np.array_equal(m.estimator_.weights_in_, ref.estimator_.weights_in_)


def test_sizing_hint_says_when_the_map_is_too_small():
    q = joint_space_eight(n_states=42)
    small = TrajectoryModel.paper(random_state=0).fit(q, cyclic=True)
    hint = sizing_hint(small)
    assert hint.startswith("the map is too small for the trajectory: 50 neurons for 41")
    assert "sigma0=25" in hint and "refit with TrajectoryModel()" in hint
    assert "n_neurons >= 123" in hint
    fits = sizing_hint(TrajectoryModel(random_state=0).fit(q, cyclic=True))
    assert fits.startswith("the map fits the trajectory (123 neurons for 41 states)")
    assert sizing_hint(object()) == ""


def test_the_supervisors_early_novelty_stop_carries_the_hint():
    from vqtam.robot import KinematicPuma, Supervisor

    q = joint_space_eight(n_states=42)
    small = TrajectoryModel.paper(random_state=0).fit(q, cyclic=True)
    sup = Supervisor(novelty_threshold=0.01)
    plant = KinematicPuma(random_state=0)
    sup.reset(plant, small, q[0], None)
    stop = sup.check_setpoint(q[1], novelty=0.5)
    assert stop.reason == "novelty" and "at step 1: the map is too small" in stop.message
    for _ in range(5):
        sup.check_setpoint(q[1], novelty=0.0)
    late = sup.check_setpoint(q[1], novelty=0.5)  # later in the run: no sizing advice
    assert late.reason == "novelty" and "too small" not in late.message


def test_the_papers_map_on_500_states_warns_in_one_line_naming_the_fix():
    # The reported case: 50 neurons for 500 states repeated one state 499 times, silently.
    q = crossing_curve("gerono", 500)  # 500 distinct states, closed by a repeat
    with pytest.warns(MapSizeWarning) as caught:
        paper = TrajectoryModel.paper(random_state=0).fit(q, cyclic=True)
    (w,) = [w for w in caught if w.category is MapSizeWarning]
    text = str(w.message)
    assert "\n" not in text and "50 neurons for 500 training states" in text
    assert "TrajectoryModel()" in text and "n_neurons >= 1500" in text
    assert map_size_problem(paper) == text
    assert rollout_error_deg(paper, q) > 5


def test_a_map_that_fits_its_data_does_not_warn(eight):
    with warnings.catch_warnings():
        warnings.simplefilter("error", MapSizeWarning)
        TrajectoryModel.paper(random_state=0).fit(eight, cyclic=True)  # the paper's own case
        TrajectoryModel(random_state=0).fit(crossing_curve("gerono", 200), cyclic=True)
        # a local-linear readout interpolates between neurons: fewer than the states is fine
        TrajectoryModel(n_neurons=20, output="llm", random_state=0).fit(
            crossing_curve("gerono", 200), cyclic=True
        )


def test_a_coarse_map_warns_of_its_quantisation_error():
    # Enough neurons, but trained too briefly to resolve the states: successive windows
    # share winners. The quantisation error rule names it.
    q = crossing_curve("gerono", 41)
    with pytest.warns(MapSizeWarning, match="quantisation error .* against a spacing"):
        TrajectoryModel(n_neurons=100, n_iter=10, init="uniform", random_state=0).fit(
            q, cyclic=True
        )


@pytest.mark.parametrize("cyclic", [True, False])
@pytest.mark.parametrize(("memory", "lag"), [(1, 1), (2, 1), (3, 2), (2, 5)])
def test_the_input_gaps_are_those_of_the_embedding(cyclic, memory, lag):
    from vqtam import delay_embed
    from vqtam.sizing import _input_gaps

    seq = np.random.default_rng(memory * 10 + lag).normal(size=(30, 3))
    x_in, _ = delay_embed(seq, memory, cyclic=cyclic, lag=lag)
    want = np.linalg.norm(np.diff(x_in, axis=0), axis=1)
    got = _input_gaps(seq, memory, lag, cyclic)
    # the same gaps between successive windows, then one more: the wrap back to the first
    # window (cyclic), or to the last window, which has no successor to be a training pair
    assert len(got) == len(want) + 1
    assert np.allclose(got[: len(want)], want)
