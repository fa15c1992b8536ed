"""The study's protocol: seeds, input noise, the measures of a reproduction, the baselines."""

import numpy as np
import pytest

from vqtam import TrajectoryModel, nrmse
from vqtam.robot import KinematicPuma, figure_eights, get_eight, reproduce
from vqtam.study.runner.protocol import (
    InputNoise,
    fit_method,
    learned_bytes,
    measure,
    order_tolerance,
    single_threaded_numba,
    teach_eight,
    unit_seeds,
)
from vqtam.study.settings import PAPER_MODEL

EIGHT = get_eight("vertical_gerono")


def test_unit_seeds_are_reproducible_and_independent():
    a = unit_seeds(0, 1, 3)
    assert a == unit_seeds(0, 1, 3)
    assert len({a.teach, a.train, a.plant, a.noise}) == 4
    others = {unit_seeds(0, k, s) for k in range(4) for s in range(5)} | {unit_seeds(1, 1, 3)}
    assert len(others) == 21


def test_single_threaded_numba_restores_the_thread_count():
    import numba

    before = numba.get_num_threads()
    with single_threaded_numba():
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == before


def test_order_tolerance_is_a_quarter_of_the_smallest_state_spacing():
    tols = np.rad2deg([order_tolerance(e) for e in figure_eights()])
    assert np.all((tols > 5.0) & (tols < 8.5))


def _loop(model, std_deg=0.0, seed=0, n=16):
    return reproduce(
        model, KinematicPuma(std_deg, random_state=seed), model.start_histories_[0], n
    )


@pytest.mark.parametrize("method", ["LookupTable", "CTH", "VQTAM"])
def test_every_method_reproduces_the_noise_free_eight_with_memory_2(method):
    taught = teach_eight(EIGHT, 0.0, 0)
    model = fit_method(method, taught, PAPER_MODEL, 0)
    log = _loop(model)
    m = measure(log, EIGHT, taught, order_tolerance(EIGHT))
    assert m["completed"] and m["whole_eight"] and m["in_order"] == 7
    assert m["visited"] == 7 and m["lobes"] == 2 and m["successor"]
    assert np.rad2deg(m["nrmse_setpoints"]) < 1e-3  # exact (VQTAM: within a millidegree)
    assert m["in_order_measured"] == 7
    assert m["between_states"] == 0.0  # every setpoint is a stored state


def test_memory_1_fails_at_the_crossing_and_the_measures_say_so():
    taught = teach_eight(EIGHT, 0.5, 1)
    model = fit_method("VQTAM", taught, {**PAPER_MODEL, "memory": 1}, 1)
    m = measure(_loop(model, 0.5, 2), EIGHT, taught, order_tolerance(EIGHT))
    assert not m["whole_eight"] and m["in_order"] <= 3 and not m["successor"]
    assert m["between_states"] > 0.0  # the blend of the crossing's two successors
    assert np.rad2deg(m["nrmse_setpoints"]) > 5.0


def test_measure_against_a_plain_nrmse():
    taught = teach_eight(EIGHT, 0.5, 3)
    model = fit_method("VQTAM", taught, PAPER_MODEL, 3)
    log = _loop(model, 0.5, 4)
    m = measure(log, EIGHT, taught, order_tolerance(EIGHT))
    desired = EIGHT.joints[:-1][(1 + np.arange(16)) % 8]
    assert m["nrmse_setpoints"] == pytest.approx(np.sqrt(np.mean((desired - log.setpoints) ** 2)))
    assert m["nrmse_measured"] == pytest.approx(nrmse(desired, log.measured))
    learned = taught[:-1][(1 + np.arange(16)) % 8]
    assert m["nrmse_retrieval"] == pytest.approx(nrmse(learned, log.setpoints))
    assert m["nrmse_retrieval"] < m["nrmse_setpoints"]  # the teaching noise is removed


def test_input_noise_gives_every_model_the_same_noise():
    taught = teach_eight(EIGHT, 0.5, 0)
    seen = {}

    class Recorder:
        memory, n_dims_ = 2, 6

        def __init__(self, name):
            self.name = name
            self.start_histories_ = [taught[[7, 0]]]

        def predict_next(self, history):
            seen.setdefault(self.name, []).append(np.array(history))
            return history[-1]

    h = taught[[7, 0]]
    for name in ("a", "b"):
        wrapped = InputNoise(Recorder(name), 0.1, random_state=5)
        for _ in range(3):
            wrapped.predict_next(h)
    np.testing.assert_array_equal(np.array(seen["a"]), np.array(seen["b"]))
    assert not np.allclose(seen["a"][0], h)  # noise was added
    noise = np.random.default_rng(5).normal(0, 0.1, 12)  # drawn in x_in order, newest first
    np.testing.assert_allclose(seen["a"][0][::-1].ravel(), h[::-1].ravel() + noise)


def test_input_noise_on_vqtam_uses_the_same_input_as_on_the_baselines():
    taught = teach_eight(EIGHT, 0.5, 0)
    vq = TrajectoryModel(**PAPER_MODEL, random_state=0).fit(taught, cyclic=True)
    h = vq.start_histories_[0]
    rng = np.random.default_rng(9)
    noise = rng.normal(0, 0.05, 12)
    noisy_history = h + noise.reshape(2, 6)[::-1]
    got = InputNoise(vq, 0.05, random_state=9).predict_next(h)
    np.testing.assert_allclose(got, vq.predict_next(noisy_history))
    assert np.allclose(InputNoise(vq, 0.0, 1).predict_next(h), vq.predict_next(h))


def test_learned_bytes_leave_out_the_training_data():
    taught = teach_eight(EIGHT, 0.0, 0)
    vq = fit_method("VQTAM", taught, PAPER_MODEL, 0)
    assert learned_bytes(vq) == (50 * 12 + 50 * 6 + 18) * 8
    lut = fit_method("LookupTable", taught, PAPER_MODEL, 0)
    assert learned_bytes(lut) == (8 * 12 + 8 * 6) * 8


# ------------------------------------------------------------------ teaching, readings
def test_the_crossing_recorded_at_each_pass_differs_only_there():
    once = teach_eight(EIGHT, 0.5, 3)
    each = teach_eight(EIGHT, 0.5, 3, crossing="each pass")
    assert np.array_equal(once[4], once[0]) and np.array_equal(once[8], once[0])
    assert not np.allclose(each[4], each[0])  # an independent noisy recording
    others = [0, 1, 2, 3, 5, 6, 7, 8]
    assert np.array_equal(once[others], each[others])  # paired: the same recordings
    # its error is the tracking noise's size, not more
    assert np.rad2deg(np.linalg.norm(each[4] - EIGHT.joints[4])) < 5 * 0.5 * np.sqrt(6)
    with pytest.raises(ValueError, match="crossing"):
        teach_eight(EIGHT, 0.5, 3, crossing="twice")


def _path(states):
    return EIGHT.cycle[list(states)]


@pytest.mark.parametrize(
    ("states", "n"),
    [
        ((0, 1, 2, 3, 4), 1),  # the paper's half: one lobe retraced
        ((4, 5, 6, 7, 0), 1),
        ((0, 1, 2, 3, 4, 5, 6, 7, 0), 2),  # the whole eight retraces both
        ((0, 1, 2, 3), 0),  # one short: the crossing is not reached again
        ((0, 1, 3, 2, 4), 0),  # out of order
        ((0, 0, 0, 0, 0), 0),  # a blend-stall at the crossing
        ((0, 1, 2, 2, 3, 4), 0),  # a repeated state breaks the run of consecutive rows
    ],
)
def test_lobes_retraced_at_its_boundaries(states, n):
    from vqtam.study.runner.protocol import lobes_retraced

    tol = order_tolerance(EIGHT)
    assert lobes_retraced(EIGHT, _path(states), tol) == n
    jitter = np.random.default_rng(0).normal(0, 0.5 * tol / np.sqrt(6), (len(states), 6))
    assert lobes_retraced(EIGHT, _path(states) + jitter, tol) == n


def test_one_step_reads_the_recorded_windows_without_carry_over():
    from vqtam.study.runner.protocol import one_step

    taught = teach_eight(EIGHT, 0.0, 0)
    tol = order_tolerance(EIGHT)
    model = fit_method("LookupTable", taught, PAPER_MODEL, 0)
    clean = one_step(model, EIGHT, taught, tol, 16)
    assert clean["whole_eight"] and clean["in_order"] == 16
    assert clean["nrmse_setpoints"] < 1e-9 and clean["between_states"] == 0.0
    # memory 1 cannot tell the crossings apart even open loop: one of its two answers is wrong
    m1 = one_step(fit_method("LookupTable", taught, {"memory": 1}, 0), EIGHT, taught, tol, 8)
    assert not m1["whole_eight"] and m1["in_order"] == 7
    noisy = one_step(InputNoise(model, np.deg2rad(20.0), 1), EIGHT, taught, tol, 16)
    assert noisy["nrmse_setpoints"] > 0.01


def test_sensor_noise_stays_in_the_delay_line():
    from vqtam.study.runner.protocol import SensorNoise

    class Echo:
        memory, n_dims_, start_histories_ = 2, 6, []

        def predict_next(self, history):
            self.seen = np.array(history)
            return history[-1]

    echo = Echo()
    sensor = SensorNoise(echo, 0.1, 0)
    h0 = np.zeros((2, 6))
    sensor.predict_next(h0)
    first = echo.seen.copy()
    h1 = np.vstack([h0[1:], np.ones((1, 6))])
    sensor.predict_next(h1)
    assert np.array_equal(echo.seen[0], first[1])  # the older measurement keeps its noise
    assert not np.allclose(echo.seen[1], 1.0)  # the new one got its own
    fresh = InputNoise(echo, 0.1, 5)
    fresh.predict_next(h1)
    assert not np.array_equal(echo.seen[0], first[1])  # InputNoise draws the window anew


def test_in_sequence_needs_every_setpoint_where_the_eight_calls_for_it():
    from types import SimpleNamespace

    taught = teach_eight(EIGHT, 0.0, 0)
    tol = order_tolerance(EIGHT)
    right = EIGHT.desired(16)
    wrong = right.copy()
    wrong[9:12] = EIGHT.cycle[[1, 2, 3]]  # lap 2 takes the first lobe again
    for sp, expected in ((right, True), (wrong, False)):
        log = SimpleNamespace(
            n_steps=16,
            setpoints=sp,
            measured=sp,
            stop_reason="completed",
            trajectory=lambda include_start=True, sp=sp: np.vstack([taught[:1], sp]),
        )
        m = measure(log, EIGHT, taught, tol)
        assert m["in_sequence"] is expected
        assert m["whole_eight"]  # every state is still reached from its predecessor
