"""Reproduction at the control rate: dense eights on the dynamic PUMA at 1 kHz (issue 5, item 3)."""

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam import TrajectoryModel
from vqtam.robot import DynamicPuma, Measurement, Plant, Supervisor, get_eight
from vqtam.robot.loop.dense import FEEDFORWARDS, dense_eight, reproduce_dense
from vqtam.robot.loop.dense_score import score_dense

DT = 1e-3
STRIDE = 10  # a via point every 10 ms
SEGMENT = 0.05  # s from one taught state to the next: 400 states at 1 kHz, 40 via points
BOUND_NRMSE_DEG = 1.0  # both modes, measured 0.50 (per step) and 0.25 (via points)
BOUND_MAX_DEG = 4.0  # measured 2.40 and 1.07
deg = np.rad2deg


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def eight():
    return get_eight("vertical_gerono")


@pytest.fixture(scope="module")
def desired(eight):
    """The jtraj eight at 1 kHz, at rest at each of its 9 states: (401, 6) rad."""
    return dense_eight(eight, DT, SEGMENT, "jtraj", multiple_of=STRIDE)


def fit(train, memory, **params):
    """The example's settings: T = 20 epochs, at least 5000 (unless given)."""
    params.setdefault("n_iter", max(5000, 20 * (len(train) - 1)))
    params.setdefault("lag", 1)  # consecutive taps, as docs/dense.md measured
    params.setdefault("random_state", 0)
    return TrajectoryModel.paper(memory=memory, **params).fit(train, cyclic=True)


LOCAL = {"n_neurons": 200, "sigma0": 5.0}


@pytest.fixture(scope="module")
def models(desired):
    via = desired[::STRIDE]
    return {
        "llm_step": fit(desired, 16, output="llm", **LOCAL),
        "llm_via": fit(via, 4, output="llm", **LOCAL),
        "winner_via": fit(via, 4, **LOCAL),
        "winner_step": fit(desired, 16, **LOCAL),
    }


def run(model, desired, mode="per_step", laps=2, supervisor="default", **kw):
    if supervisor == "default":
        step = np.abs(np.diff(desired, axis=0)).max(axis=0)
        supervisor = Supervisor(max_joint_step=1.5 * step + np.deg2rad(0.5))
    if mode == "via_points":
        kw.setdefault("via_period", STRIDE * DT)
    # torque_limits=None: the dense eights (up to 1528 deg/s) are beyond its motors
    plant = DynamicPuma(payload_kg=2.0, q0=desired[0], torque_limits=None)
    n = laps * (len(desired) - 1)
    return reproduce_dense(
        model,
        plant,
        model.start_histories_[0],
        n * DT,
        mode,
        supervisor=supervisor,
        move_to_start=False,
        **kw,
    )


# ---------------------------------------------------------------------------- behaviour
@pytest.mark.parametrize(("mode", "name"), [("per_step", "llm_step"), ("via_points", "llm_via")])
def test_local_linear_model_goes_round_the_dense_eight_at_1khz(eight, desired, models, mode, name):
    log = run(models[name], desired, mode)
    assert log.completed and log.n_steps == 800
    assert np.allclose(np.diff(log.timestamps), DT)  # one row per 1 ms control tick
    score = score_dense(log, desired, eight.cycle)
    assert score.states_in_order >= 16  # both laps, both lobes, in order
    assert deg(score.nrmse) < BOUND_NRMSE_DEG
    assert deg(score.max_deviation) < BOUND_MAX_DEG
    assert abs(score.delay) <= 0.005


SEEDS = range(5)  # a behaviour holds over a spread of seeds, stated as a share (issue 20)


@pytest.mark.blas
def test_plain_vqtam_with_the_papers_map_stalls_on_the_dense_eight(eight, desired):
    # 50 neurons for 400 states: the winner's output is a prototype behind the arm. Over 5
    # training seeds every run stalls (no state in order); those the velocity rule does not
    # stop end more than 5 deg off (one seed's run once went round on another machine's bits:
    # one run is not a fact)
    stalled, far = 0, []
    for seed in SEEDS:
        model = TrajectoryModel.paper(memory=16, random_state=seed, n_iter=5000, lag=1)
        log = run(model.fit(desired, cyclic=True), desired)
        score = score_dense(log, desired, eight.cycle)
        stalled += score.states_in_order == 0 and not score.went_round
        if log.completed:
            far.append(deg(score.nrmse) > 5.0)
    assert stalled == len(SEEDS)
    assert len(far) >= 3 and all(far)


def test_plain_vqtam_per_step_jumps_between_prototypes(eight, desired, models):
    # 200 neurons for 400 states: unsupervised it gets round, but its setpoints jump by
    # more than the path ever moves in a tick, and the per-tick velocity rule stops it
    free = run(models["winner_step"], desired, supervisor=None)
    jump = np.abs(np.diff(free.setpoints, axis=0)).max()
    assert jump > 1.5 * np.abs(np.diff(desired, axis=0)).max()  # measured 2.39 vs 0.89 deg
    stopped = run(models["winner_step"], desired)
    assert stopped.stop_reason == "velocity" and stopped.n_steps < 400


def test_plain_vqtam_is_enough_for_the_via_points(eight, desired, models):
    # the honest other side: 40 via points, 200 neurons, and plain VQTAM goes round
    log = run(models["winner_via"], desired, "via_points")
    score = score_dense(log, desired, eight.cycle)
    assert log.completed and score.went_round and deg(score.nrmse) < BOUND_NRMSE_DEG


@pytest.mark.blas
def test_memory_2_cannot_leave_the_crossing(eight, desired):
    # at 1 kHz two ticks at rest on the crossing say nothing about the branch: over 5 seeds no
    # run reproduces the eight, each is stopped by the supervisor or ends more than 5 deg off
    # the path (one run is not a fact: which of the two a seed gives moved with the last bits)
    for seed in SEEDS:
        log = run(fit(desired, 2, output="llm", random_state=seed, **LOCAL), desired)
        score = score_dense(log, desired, eight.cycle)
        assert not log.completed or deg(score.nrmse) > 5.0, (seed, log.stop_message)


@pytest.mark.parametrize("feedforward", ["none", "difference"])
def test_without_the_implied_feedforward_the_arm_falls_behind(eight, desired, models, feedforward):
    score = score_dense(
        run(models["llm_step"], desired, feedforward=feedforward), desired, eight.cycle
    )
    assert not score.went_round


@pytest.mark.parametrize("name", ["llm_step", "winner_step"])
def test_setpoints_are_the_predictions_from_the_measured_ticks(desired, models, name):
    # oracle: the fast path (plain) and predict_next (LLM) give model.predict_next of the
    # measured history at every tick
    model = models[name]
    plant = DynamicPuma(payload_kg=2.0, q0=desired[0])
    log = reproduce_dense(model, plant, model.start_histories_[0], 0.06, move_to_start=False)
    path = np.vstack([model.start_histories_[0], log.measured])
    m = model.memory
    expected = np.array([model.predict_next(path[k : k + m]) for k in range(log.n_steps)])
    assert np.allclose(log.setpoints, expected, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- stub plant
class StubPlant(Plant):
    """Reaches every reference sample exactly, plus a fixed offset; records what it got."""

    dt = DT
    exact_readings = True  # an ideal arm: the supervisor's echo rule leaves it alone

    def __init__(self, q0, offset=0.0, fail_at=None, jump_at=None, qlim=np.pi):
        self.qlim = np.array([[-qlim] * 6, [qlim] * 6])
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(6)
        self.t = 0.0
        self.offset = offset
        self.fail_at = fail_at
        self.jump_at = jump_at
        self.calls = []

    n_joints = 6
    qlim = None  # set per instance

    def command(self, setpoint):
        self.q = self.validate_setpoint(setpoint)
        self.t += 1.0

    def track(self, q_ref, qd_ref=None, qdd_ref=None):
        self.calls.append((np.array(q_ref), np.array(qd_ref), np.array(qdd_ref)))
        self.q = np.array(q_ref, dtype=float) + self.offset
        if self.jump_at is not None and len(self.calls) == self.jump_at + 1:
            self.q[0] += np.deg2rad(20.0)
        self.qd = np.array(qd_ref, dtype=float)
        self.t += self.dt

    def read(self, timeout=None):
        if self.fail_at is not None and len(self.calls) == self.fail_at + 1:
            return None
        return Measurement(self.q.copy(), self.t, self.qd.copy())

    @property
    def robot(self):
        return None  # no forward kinematics needed


class Ramp:
    """A model that predicts the last state plus a constant step (memory 2)."""

    memory = 2
    n_dims_ = 6

    def __init__(self, step, jump_at_call=None, jump=0.0):
        self.step = np.asarray(step, dtype=float)
        self.calls = 0
        self.jump_at_call = jump_at_call
        self.jump = jump

    def predict_next(self, history):
        self.calls += 1
        out = np.asarray(history)[-1] + self.step
        if self.calls == self.jump_at_call:
            out = out + self.jump
        return out


def test_per_step_feedforward_is_what_the_prediction_implies():
    step = np.full(6, 1e-3)
    plant = StubPlant(np.zeros(6), offset=2e-4)
    log = reproduce_dense(Ramp(step), plant, np.zeros((2, 6)), 0.01, move_to_start=False)
    assert log.completed and log.n_steps == 10 == len(plant.calls)
    meas = np.vstack([np.zeros(6), log.measured])
    for k, (q, qd, qdd) in enumerate(plant.calls):
        assert np.allclose(q, meas[k] + step)
        assert np.allclose(qd, (q - meas[k]) / DT)  # implied: from the measured joints
        prev = np.zeros(6) if k == 0 else plant.calls[k - 1][1]
        assert np.allclose(qdd, (qd - prev) / DT)


def test_feedforward_options_oracle():
    sp, q, sp_prev, qd_prev = np.array([2.0]), np.array([1.5]), np.array([1.8]), np.array([100.0])
    assert FEEDFORWARDS["implied"](sp, q, sp_prev, qd_prev, DT) == pytest.approx((500.0, 4e5))
    assert FEEDFORWARDS["difference"](sp, q, sp_prev, qd_prev, DT) == pytest.approx((200, 1e5))
    assert FEEDFORWARDS["none"](sp, q, sp_prev, qd_prev, DT) == (0.0, 0.0)


@pytest.mark.parametrize("segment_start", ["measured", "reference"])
def test_via_segments_are_the_toolboxs_jtraj_between_predictions(segment_start):
    from roboticstoolbox import jtraj

    step = np.linspace(0.01, 0.03, 6)
    offset = 1e-3
    plant = StubPlant(np.zeros(6), offset=offset)
    model = Ramp(step)
    log = reproduce_dense(
        model,
        plant,
        np.zeros((2, 6)),
        0.03,
        "via_points",
        via_period=STRIDE * DT,
        segment_start=segment_start,
        move_to_start=False,
    )
    assert log.completed and log.n_steps == 30
    h = np.zeros((2, 6))
    q_r, qd_r = np.zeros(6), np.zeros(6)
    t = np.arange(STRIDE + 1) * DT
    for j in range(3):
        ticks = slice(j * STRIDE, (j + 1) * STRIDE)
        if j:
            h = np.vstack([h[1:], log.measured[j * STRIDE - 1]])
            if segment_start == "measured":
                q_r, qd_r = log.measured[j * STRIDE - 1], plant.calls[j * STRIDE - 1][1]
        p1 = h[-1] + step
        p2 = p1 + step
        tr = jtraj(q_r, p1, t, qd0=qd_r, qd1=(p2 - q_r) / (2 * STRIDE * DT))
        assert np.allclose(log.setpoints[ticks], tr.q[1:], atol=1e-12)
        assert np.allclose(log.setpoints[(j + 1) * STRIDE - 1], p1)  # through the via point
        q_r, qd_r = tr.q[-1], tr.qd[-1]
    assert model.calls == 6  # two predictions per via point: the next one and one ahead


def test_jtraj_rest_stops_at_every_via_point():
    plant = StubPlant(np.zeros(6))
    reproduce_dense(
        Ramp(np.full(6, 0.01)),
        plant,
        np.zeros((2, 6)),
        0.03,
        "via_points",
        via_period=STRIDE * DT,
        interpolation="jtraj_rest",
        move_to_start=False,
    )
    qd = np.array([c[1] for c in plant.calls])
    assert np.allclose(qd[STRIDE - 1 :: STRIDE], 0.0, atol=1e-9)
    assert qd.max() > 1.0


# ---------------------------------------------------------------------------- supervisor at 1 kHz
def test_missing_feedback_stops_within_the_tick():
    plant = StubPlant(np.zeros(6), fail_at=37)
    log = reproduce_dense(
        Ramp(np.full(6, 1e-3)), plant, np.zeros((2, 6)), 0.1, move_to_start=False
    )
    assert log.stop_reason == "feedback_timeout" and log.stop_step == 37 == log.n_steps
    assert len(plant.calls) == 38  # the tick whose measurement never came
    assert np.allclose(log.held_setpoint, log.setpoints[-1])


def test_joint_limit_setpoint_is_never_sent():
    plant = StubPlant(np.zeros(6))
    sup = Supervisor(max_joint_step=None, novelty_threshold=None)
    log = reproduce_dense(
        Ramp(np.array([0.1, 0, 0, 0, 0, 0])),
        plant,
        np.zeros((2, 6)),
        0.1,
        supervisor=sup,
        move_to_start=False,
    )
    # setpoint k = 0.1 (k + 1) rad crosses pi - 2 deg at k = 31
    assert log.stop_reason == "joint_limit" and log.n_steps == 31 == len(plant.calls)
    assert log.rejected_setpoint[0] == pytest.approx(3.2)
    assert "joint 1" in log.stop_message


def test_via_point_jump_is_stopped_at_the_tick_it_would_exceed_the_velocity_bound():
    from roboticstoolbox import jtraj

    step = np.full(6, 0.01)
    bound = np.deg2rad(5.0)
    model = Ramp(step, jump_at_call=5, jump=0.8)  # the third via point jumps 0.8 rad
    plant = StubPlant(np.zeros(6))
    sup = Supervisor(max_joint_step=bound, novelty_threshold=None)
    log = reproduce_dense(
        model,
        plant,
        np.zeros((2, 6)),
        0.05,
        "via_points",
        via_period=STRIDE * DT,
        supervisor=sup,
        move_to_start=False,
    )
    # oracle: the third segment, from the second via point, as jtraj plans it
    q_r = log.setpoints[2 * STRIDE - 1]
    qd_r = plant.calls[2 * STRIDE - 1][1]
    p1 = q_r + step + 0.8
    tr = jtraj(q_r, p1, np.arange(STRIDE + 1) * DT, qd0=qd_r, qd1=(p1 + step - q_r) / 0.02)
    first_bad = int(np.argmax(np.abs(np.diff(tr.q, axis=0)).max(axis=1) > bound))
    assert log.stop_reason == "velocity"
    assert log.n_steps == 2 * STRIDE + first_bad == len(plant.calls)


def test_novelty_stops_the_tick_after_a_far_measurement(desired, models):
    model = models["llm_step"]
    plant = StubPlant(desired[0], jump_at=50, qlim=2 * np.pi)
    log = reproduce_dense(
        model, plant, model.start_histories_[0], 0.2, supervisor=Supervisor(), move_to_start=False
    )
    # tick 50's measurement is 20 deg off (joint 1): logged, and the prediction from it is
    # not sent
    assert log.stop_reason == "novelty" and log.n_steps == 51 == len(plant.calls)


def test_numba_threads_are_restored(desired, models):
    before = numba.get_num_threads()
    model = models["llm_step"]
    reproduce_dense(model, StubPlant(desired[0], qlim=2 * np.pi), model.start_histories_[0], 0.005)
    assert numba.get_num_threads() == before


# ---------------------------------------------------------------------------- files
def test_log_file_holds_every_tick(tmp_path):
    path = tmp_path / "dense.csv"
    log = reproduce_dense(
        Ramp(np.full(6, 1e-3)), StubPlant(np.zeros(6)), np.zeros((2, 6)), 0.02, log_path=path
    )
    back = type(log).load(path)
    assert back.n_steps == 20 and np.allclose(back.measured, log.measured)
    assert back.meta["mode"] == "per_step" and back.meta["dt"] == DT
    assert not (tmp_path / "dense.csv.journal.csv").exists()


# ---------------------------------------------------------------------------- data
@settings(max_examples=15, deadline=None)
@given(st.integers(1, 25))
def test_dense_eight_period_is_a_whole_number_of_via_periods(multiple_of):
    eight = get_eight("saddle_3d")
    raw = eight.dense(DT, SEGMENT, method="mstraj", tacc=0.2 * SEGMENT)
    q = dense_eight(eight, DT, SEGMENT, "mstraj", multiple_of=multiple_of)
    assert (len(q) - 1) % multiple_of == 0 and len(q) - len(raw) < multiple_of
    assert np.array_equal(q[: len(raw)], raw)
    assert np.array_equal(q[len(raw) - 1 :], np.repeat(raw[-1:], len(q) - len(raw) + 1, axis=0))
    assert np.allclose(q[-1], q[0])


# ---------------------------------------------------------------------------- bad input
def test_bad_arguments_are_named():
    ramp, h = Ramp(np.zeros(6)), np.zeros((2, 6))
    with pytest.raises(TypeError, match="control step `dt` and `track"):
        reproduce_dense(ramp, type("NoTrack", (StubPlant,), {"track": None})(np.zeros(6)), h, 0.1)
    plant = StubPlant(np.zeros(6))
    with pytest.raises(ValueError, match="mode must be one of 'per_step', 'via_points'"):
        reproduce_dense(ramp, plant, h, 0.1, "spline")
    with pytest.raises(ValueError, match="needs via_period"):
        reproduce_dense(ramp, plant, h, 0.1, "via_points")
    with pytest.raises(ValueError, match="via_period must be a whole number of control ticks"):
        reproduce_dense(ramp, plant, h, 0.1, "via_points", via_period=0.0105)
    with pytest.raises(ValueError, match="interpolation must be one of 'jtraj', 'jtraj_rest'"):
        reproduce_dense(ramp, plant, h, 0.1, "via_points", via_period=0.01, interpolation="x")
    with pytest.raises(ValueError, match="segment_start must be one of"):
        reproduce_dense(ramp, plant, h, 0.1, "via_points", via_period=0.01, segment_start="x")
    with pytest.raises(ValueError, match="feedforward must be one of 'implied'"):
        reproduce_dense(ramp, plant, h, 0.1, feedforward="magic")
    with pytest.raises(ValueError, match="duration_s must be a finite number"):
        reproduce_dense(ramp, plant, h, -1.0)
    with pytest.raises(ValueError, match=r"initial_history must have shape \(memory, n_joints\)"):
        reproduce_dense(ramp, plant, np.zeros((3, 6)), 0.1)
    with pytest.raises(ValueError, match="log_path must end in .csv or .npz"):
        reproduce_dense(ramp, plant, h, 0.1, log_path="run.txt")
    with pytest.raises(TypeError, match="meta must hold JSON-compatible values"):
        reproduce_dense(ramp, plant, h, 0.1, meta={"x": object()})
    assert plant.calls == []  # nothing moved


def _goes_round(model, eight, desired, mode):
    log = run(model, desired, mode)
    score = score_dense(log, desired, eight.cycle)
    return bool(
        log.completed
        and score.states_in_order >= 16
        and deg(score.nrmse) < BOUND_NRMSE_DEG
        and deg(score.max_deviation) < BOUND_MAX_DEG
    )


@pytest.mark.slow
@pytest.mark.blas
@pytest.mark.parametrize("mode", ["per_step", "via_points"])
def test_every_eight_goes_round_both_ways_with_llm(mode):
    # the docs' table: LLM, 200 neurons, memory 16 per tick / 4 per via point. A claim over
    # 4 eights x 2 paths x 5 seeds = 40 runs per mode: at least 90 % go round both laps within
    # the bounds, and every (eight, path) in at least 3 of its 5 seeds (one seed's run stopped
    # on velocity, 1.90 deg in a step against a bound of 1.74: a single run is not a fact)
    per_case = {}
    for name in ("vertical_gerono", "horizontal_bernoulli", "sagittal_gerono", "saddle_3d"):
        eight = get_eight(name)
        for path in ("jtraj", "mstraj"):
            desired = dense_eight(eight, DT, SEGMENT, path, multiple_of=STRIDE)
            train, memory = (desired, 16) if mode == "per_step" else (desired[::STRIDE], 4)
            per_case[name, path] = [
                _goes_round(
                    TrajectoryModel.paper(
                        memory=memory,
                        random_state=seed,
                        output="llm",
                        n_iter=max(5000, 20 * (len(train) - 1)),
                        lag=1,
                        **LOCAL,
                    ).fit(train, cyclic=True),
                    eight,
                    desired,
                    mode,
                )
                for seed in SEEDS
            ]
    runs = [ok for oks in per_case.values() for ok in oks]
    assert sum(runs) >= 0.9 * len(runs), per_case
    assert all(sum(oks) >= 3 for oks in per_case.values()), per_case
