"""The novelty rule on an arm with revolute and prismatic joints (issue 16, item 4): the
residual to the winner is judged per joint kind (rad, m), never summed; it was switched off
on the Stanford arm."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vqtam
from vqtam.robot import KinematicArm, Supervisor, read_log, reproduce
from vqtam.robot.safety.novelty_kinds import NoveltySplit

PRISMATIC = np.array([False, False, True, False, False, False])  # the Stanford arm


def _cycle(n=12):
    """A joint-space figure-eight around the Stanford's pose: joint 3 moves +-40 mm."""
    t = np.linspace(0.0, 2 * np.pi, n + 1)[:-1, None]
    amp = np.array([0.3, 0.2, 0.04, 0.25, 0.15, 0.1])
    phase = np.hstack([np.sin(t), np.sin(2 * t), np.sin(t), np.cos(t), np.sin(2 * t), np.sin(t)])
    return KinematicArm("Stanford").read().q + amp * phase


@pytest.fixture(scope="module")
def model():
    return vqtam.TrajectoryModel(memory=2, random_state=0).fit(_cycle(), cyclic=True)


def _run(model, history, tmp_path=None, sup=None):
    plant = KinematicArm("Stanford", 0.0, q0=history[-1])
    path = None if tmp_path is None else tmp_path / "run.csv"
    return reproduce(model, plant, history, 6, sup or Supervisor(), path)


def _thresholds(model):
    sup = Supervisor()
    sup.reset(KinematicArm("Stanford", 0.0), model, model.start_histories_[0][-1], None)
    return sup.novelty_threshold_


def test_a_start_displaced_along_the_slider_is_stopped_in_mm(model):
    thr = _thresholds(model)
    h = model.start_histories_[0] + np.eye(6)[2] * (thr[1] + 0.03)  # 3 cm beyond, joint 3 only
    log = _run(model, h)
    assert not log.completed and log.stop_reason == "novelty", log.stop_message
    assert "prismatic part is" in log.stop_message and " mm from its winner" in log.stop_message
    assert f"prismatic novelty threshold {1e3 * thr[1]:.2f} mm" in log.stop_message
    assert "deg" not in log.stop_message.split(" at step")[0]


def test_a_start_displaced_on_a_revolute_joint_is_stopped_in_deg(model):
    thr = _thresholds(model)
    h = model.start_histories_[0] + np.eye(6)[0] * (thr[0] + np.deg2rad(10.0))  # joint 1 only
    log = _run(model, h)
    assert not log.completed and log.stop_reason == "novelty", log.stop_message
    assert "revolute part is" in log.stop_message and " deg from its winner" in log.stop_message
    assert "mm" not in log.stop_message.split(" at step")[0]


def test_the_learned_start_passes_and_the_log_records_both_thresholds(model, tmp_path):
    log = _run(model, model.start_histories_[0], tmp_path)
    assert log.completed, log.stop_message
    split = NoveltySplit(model, PRISMATIC)
    qe = split.training_error()
    margin = np.deg2rad(5.0)  # the supervisor's default: 5 deg on angles, 5 mm on the slider
    want = {"revolute_rad": 3.0 * qe[0] + margin, "prismatic_m": 3.0 * qe[1] + 0.005}
    assert log.meta["novelty_threshold"] == pytest.approx(want)
    assert read_log(tmp_path / "run.csv").meta["novelty_threshold"] == pytest.approx(want)


def test_a_pair_of_thresholds_is_taken_and_a_bad_one_refused(model):
    h = model.start_histories_[0] + np.eye(6)[2] * 0.02  # 20 mm on the slider
    sup = Supervisor(novelty_threshold=(np.deg2rad(5.0), 0.05))  # 50 mm: passes
    assert _run(model, h, sup=sup).completed
    assert np.array_equal(sup.novelty_threshold_, [np.deg2rad(5.0), 0.05])
    tight = _run(model, h, sup=Supervisor(novelty_threshold=(np.deg2rad(5.0), 0.01)))
    assert tight.stop_reason == "novelty" and "prismatic novelty threshold 10.00 mm" in (
        tight.stop_message
    )
    with pytest.raises(ValueError, match="novelty_threshold"):
        Supervisor(novelty_threshold=(0.1, -1.0))
    with pytest.raises(ValueError, match=r"a pair \(revolute rad, prismatic m\)"):
        _run(model, model.start_histories_[0], sup=Supervisor(novelty_threshold=(1, 2, 3)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_kinds_split_the_models_own_distance_on_both_paths(model, seed):
    rng = np.random.default_rng(seed)
    h = model.start_histories_[0] + rng.normal(0.0, 0.1, (model.n_history_, 6))
    split = NoveltySplit(model, PRISMATIC)
    parts = split.of_history(h)
    # the same winner (eq. 6): the two parts' squares sum to the model's squared distance
    assert np.hypot(*parts) == pytest.approx(model.novelty(h), rel=1e-9, abs=1e-12)
    fast = model.fast_path()
    fast.reset(h)
    fast.predict(fast.x_in.copy())
    assert np.allclose(split.of_fast(fast), parts, rtol=1e-9, atol=1e-12)
    shifted = h.copy()
    shifted[:, 2] += 1.0  # a metre on the slider moves the prismatic part only, if the
    far = split.of_history(shifted)  # winner stays; any winner leaves it >= 1 m - learned span
    assert far[1] > 0.9


def test_the_dense_sources_measure_the_two_parts_as_the_setpoint_loop_does(model):
    # no vqtam dense plant runs the Stanford (its dynamic model is refused, issue 16 item 4),
    # so the dense loops' reference sources are driven directly with the supervisor's request
    from vqtam.robot.loop.dense_per_step import PerStep
    from vqtam.robot.loop.dense_via_points import ViaPoints

    split = NoveltySplit(model, PRISMATIC)
    h = model.start_histories_[0] + np.eye(6)[2] * 0.04
    qd0 = np.zeros(6)
    want = split.of_history(h)
    per_step = PerStep(model, h, split, "implied", 0.001, qd0).next(h[-1])[3]
    via = ViaPoints(model, h, split, "jtraj", "measured", 4, 0.001, qd0).next(h[-1])[3]
    assert np.allclose(per_step, want) and np.allclose(via, want) and want[1] > 0.04


def test_a_context_models_label_columns_belong_to_neither_kind():
    via = _cycle()
    other = via + np.eye(6)[2] * 0.02  # a second trajectory, 20 mm along the slider
    ctx = vqtam.TrajectoryModel(memory=2, context="label", random_state=0)
    ctx.fit([via, other], cyclic=True)
    bound = ctx.select(1)
    split = NoveltySplit(bound, PRISMATIC)
    h = bound.start_histories_[0]
    parts = split.of_history(h)
    x = ctx._row(h, 1)[0]
    w = ctx.estimator_.weights_in_[ctx.winner(h, label=1)]
    n = 2 * 6  # memory taps x joints; the rest of x_in is the label
    assert np.allclose(parts, [np.linalg.norm((x - w)[:n][np.tile(~PRISMATIC, 2)]),
                               np.linalg.norm((x - w)[:n][np.tile(PRISMATIC, 2)])])  # fmt: skip
    assert np.hypot(*parts) <= ctx.novelty(h, label=1) + 1e-12
