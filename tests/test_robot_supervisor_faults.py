"""The fault table's robot rows (docs/faults.md, "Robot faults"): one test per row.

Each test drives a fault-injecting driver (:mod:`robot_faults`) through the loop and asserts the
stop reason and step, the number of commands sent after the fault, the one hold of the last
safe setpoint and the log on disk (:func:`robot_faults.check_stop`).
"""

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vqtam
from robot_faults import FaultDriver, Replay, blocking, check_stop, frozen
from vqtam.robot import (
    DynamicPuma,
    KinematicPuma,
    Measurement,
    Supervisor,
    get_eight,
    reproduce,
    teach,
)
from vqtam.robot.loop.dense import dense_eight, min_segment_time, reproduce_dense
from vqtam.robot.plants.kinematics import arm_points, ee_positions
from vqtam.robot.plants.obstacles import Sphere
from vqtam.robot.safety.supervisor import PUMA560_JOINT_SPEED

EIGHT = get_eight("vertical_gerono")
K = 3  # the step at which faults are injected
DEG = np.pi / 180


def sparse(fault, tmp_path, supervisor=None, model=None, plant=None, n_steps=8, at=K + 1):
    """Replay the eight on a kinematic PUMA; the reading of step K (read K + 1) is faulty."""
    model = model or Replay(EIGHT.cycle)
    start = model.start() if isinstance(model, Replay) else model.start_histories_[0]
    drv = FaultDriver(plant or KinematicPuma(0.5, random_state=1), fault, at=at)
    path = tmp_path / "log.csv"
    log = reproduce(model, drv, start, n_steps, supervisor or Supervisor(), log_path=path)
    return log, path, drv


# ---------------------------------------------------------------------------- malformed readings
MALFORMED = {
    "none": lambda d, m: None,
    "bare_array": lambda d, m: m.q,
    "tuple": lambda d, m: (m.q, m.timestamp),
    "q_string": lambda d, m: Measurement("0 0 0 0 0 0", m.timestamp),
    "q_dict": lambda d, m: Measurement({"q": m.q}, m.timestamp),
    "q_strings": lambda d, m: Measurement(["a"] * 6, m.timestamp),
    "q_bool": lambda d, m: Measurement(np.ones(6, dtype=bool), m.timestamp),
    "q_complex": lambda d, m: Measurement(m.q + 1j, m.timestamp),
    "q_short": lambda d, m: Measurement(m.q[:5], m.timestamp),
    "q_long": lambda d, m: Measurement(np.r_[m.q, 0.0], m.timestamp),
    "q_nan": lambda d, m: Measurement(np.where(np.arange(6) == 2, np.nan, m.q), m.timestamp),
    "q_inf": lambda d, m: Measurement(np.full(6, np.inf), m.timestamp),
    "q_2d": lambda d, m: Measurement(m.q[None, :], m.timestamp),
    "timestamp_nan": lambda d, m: Measurement(m.q, float("nan")),
    "timestamp_string": lambda d, m: Measurement(m.q, "now"),
    "qd_string": lambda d, m: Measurement(m.q, m.timestamp, "fast"),
    "qd_short": lambda d, m: Measurement(m.q, m.timestamp, np.zeros(3)),
}
REASON = {"none": "feedback_timeout"}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_a_malformed_reading_is_a_stop(name, tmp_path):
    log, path, drv = sparse(MALFORMED[name], tmp_path)
    check_stop(log, path, drv, REASON.get(name, "invalid_measurement"), K)
    assert np.array_equal(log.rejected_setpoint, drv.sent[-1][1])


def test_a_stale_timestamp_is_a_stop(tmp_path):
    log, path, drv = sparse(lambda d, m: Measurement(m.q, m.timestamp - 1.0), tmp_path)
    check_stop(log, path, drv, "stale_measurement", K)


def test_a_read_that_raises_is_a_stop(tmp_path):
    def boom(d, m):
        raise ConnectionError("driver lost the robot")

    log, path, drv = sparse(boom, tmp_path)
    check_stop(log, path, drv, "plant_error", K)
    assert "ConnectionError" in log.stop_message


def test_a_command_that_raises_is_a_stop(tmp_path):
    class Refusing(KinematicPuma):
        def command(self, setpoint):
            if self.n_commands == K + 1:
                self.n_commands += 1
                raise RuntimeError("controller fault")
            super().command(setpoint)

    log, path, drv = sparse(None, tmp_path, plant=Refusing(0.5, random_state=1))
    check_stop(log, path, drv, "plant_error", K)


# ---------------------------------------------------------------------------- a read that blocks
def test_a_read_that_blocks_past_its_timeout_is_stopped_by_the_loop(tmp_path):
    t0 = time.perf_counter()
    try:
        log, path, drv = sparse(blocking, tmp_path, Supervisor(timeout=0.2))
        elapsed = time.perf_counter() - t0
    finally:
        pass
    drv.released.set()  # let the blocked worker thread end
    check_stop(log, path, drv, "feedback_timeout", K)
    assert "watchdog" in log.stop_message
    assert elapsed < 0.2 * 1.1 + 0.01 + 1.0  # the deadline, plus the run itself


def test_a_read_that_blocks_at_the_start_is_stopped_before_any_step(tmp_path):
    log, path, drv = sparse(blocking, tmp_path, Supervisor(timeout=0.1), at=0)
    drv.released.set()
    check_stop(log, path, drv, "feedback_timeout", 0)
    assert log.stop_message.startswith("at the start")


# ---------------------------------------------------------------------------- frozen encoder
def test_a_frozen_encoder_on_the_nine_state_eight_stops_at_its_first_reading(tmp_path):
    taught = teach(KinematicPuma(0.5, random_state=0), EIGHT.joints)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    log, path, drv = sparse(frozen, tmp_path, model=model)
    check_stop(log, path, drv, "frozen_measurement", K)
    assert np.array_equal(log.rejected_measurement, drv.frozen_q)


def test_a_frozen_encoder_is_not_flagged_while_the_arm_is_told_to_stay(tmp_path):
    # boundary: the same reading while the setpoint does not move is no fault
    still = Replay(np.repeat(EIGHT.cycle[:1], 3, axis=0))
    plant = KinematicPuma(0.0, random_state=1, q0=EIGHT.cycle[0])
    log, _, drv = sparse(frozen, tmp_path, model=still, plant=plant)
    assert log.completed, log.stop_message


def dense_run(drv, model, duration, supervisor, tmp_path, stride=10, **kw):
    path = tmp_path / "dense.csv"
    log = reproduce_dense(
        model,
        drv,
        model.start(),
        duration,
        "via_points",
        via_period=stride * 1e-3,
        **kw,
        supervisor=supervisor,
        move_to_start=False,
        log_path=path,
    )
    return log, path


def test_a_frozen_encoder_on_a_dense_eight_stops_within_half_a_degree_of_commanded_motion(
    tmp_path,
):
    desired = dense_eight(EIGHT, 1e-3, 0.05, "jtraj", multiple_of=10)
    model = Replay(desired[:-1:10])
    onset = 120  # ticks: the arm is moving
    drv = FaultDriver(DynamicPuma(q0=desired[0]), frozen, at=onset)
    log, path = dense_run(drv, model, 0.4, Supervisor(), tmp_path)
    late = log.stop_step - onset
    check_stop(log, path, drv, "frozen_measurement", onset + late, after=late)
    assert 0 <= late <= 20  # 20 ms
    commanded = np.abs(drv.sent[-1][1] - drv.sent[onset][1]) if late else None
    assert late == 0 or commanded.max() > 0.5 * DEG


# ---------------------------------------------------------------------------- speed limits
def test_a_setpoint_stream_faster_than_the_arm_is_stopped_at_the_first_tick_too_fast(tmp_path):
    desired = dense_eight(EIGHT, 1e-3, 0.05, "jtraj", multiple_of=10)  # up to 887 deg/s
    model = Replay(desired[:-1:10])
    spy = FaultDriver(DynamicPuma(q0=desired[0]))
    dense_run(spy, model, 0.4, Supervisor(max_joint_speed=None), tmp_path)
    sent = np.array([sp for _, sp in spy.sent])
    steps = np.abs(np.diff(np.vstack([model.start()[-1], sent]), axis=0)) / 1e-3
    qd = np.abs([m.qd for m in spy.readings])
    limit = PUMA560_JOINT_SPEED
    first_sp = int(np.flatnonzero(np.any(steps > limit, axis=1))[0])  # never sent
    first_m = int(np.flatnonzero(np.any(qd > limit, axis=1))[0])  # the arm measured too fast
    first = min(first_sp, first_m)
    drv = FaultDriver(DynamicPuma(q0=desired[0]), None, at=first)
    log, path = dense_run(drv, model, 0.4, Supervisor(max_joint_speed=limit), tmp_path)
    check_stop(log, path, drv, "speed", first)
    assert "speed limit" in log.stop_message
    assert ("setpoint" if first_sp <= first_m else "measured") in log.stop_message


@pytest.mark.parametrize(
    "name",
    [
        "vertical_gerono",
        pytest.param("horizontal_bernoulli", marks=pytest.mark.slow),
        pytest.param("sagittal_gerono", marks=pytest.mark.slow),
        pytest.param("saddle_3d", marks=pytest.mark.slow),
    ],
)
def test_the_dense_eights_timed_for_the_pumas_limits_run_within_them(name, tmp_path):
    eight = get_eight(name)
    # timed at 80 % of the limits: the loop's re-planning from the measured arm and the arm's
    # own overshoot need the rest (measured: up to 16 % above the planned path's peak)
    seg = min_segment_time(eight, 0.8 * PUMA560_JOINT_SPEED)
    desired = dense_eight(eight, 1e-3, seg, "jtraj", multiple_of=50)
    assert np.all(np.abs(np.diff(desired, axis=0)).max(axis=0) / 1e-3 <= PUMA560_JOINT_SPEED)
    model = Replay(desired[:-1:50])
    drv = FaultDriver(DynamicPuma(q0=desired[0]))
    sup = Supervisor(max_joint_speed=PUMA560_JOINT_SPEED)
    # a continuous reference: segments that start at the measured arm jump by its lag
    log, _ = dense_run(drv, model, 8 * seg, sup, tmp_path, 50, segment_start="reference")
    assert log.completed, log.stop_message
    speeds = np.abs(np.diff(log.setpoints, axis=0)) / 1e-3
    assert np.all(speeds <= PUMA560_JOINT_SPEED)


def test_a_measured_jump_faster_than_the_arm_is_a_stop(tmp_path):
    # the kinematic plant takes 1 s per step; the eight's steps stay below 40 deg/s, an encoder
    # that lies by 60 deg on joint 1 does not
    limit = Supervisor(max_joint_speed=np.full(6, 40 * DEG))
    ok, _, _ = sparse(None, tmp_path, limit)
    assert ok.completed, ok.stop_message
    lie = lambda d, m: Measurement(m.q + 60 * DEG * (np.arange(6) == 0), m.timestamp)  # noqa: E731
    log, path, drv = sparse(lie, tmp_path, Supervisor(max_joint_speed=np.full(6, 40 * DEG)))
    check_stop(log, path, drv, "speed", K)
    assert log.stop_message.startswith("measured joint 1")


# ---------------------------------------------------------------------------- swept collision
def thin_sphere():
    """A 2 cm ball at the tool's path half way from state 3 to state 4 of the vertical eight."""
    a, b = EIGHT.cycle[3], EIGHT.cycle[4]
    return Sphere(tuple(ee_positions((a + b) / 2)), 0.01), a, b


def test_the_point_check_misses_the_thin_sphere_the_sweep_catches(tmp_path):
    ball, a, b = thin_sphere()
    clearance = 0.02
    for q in (a, b):  # at the setpoints the arm is clear of it
        assert ball.signed_distance(arm_points(q)[0]).min() > clearance
    plant = KinematicPuma(0.0, random_state=1)
    points = Supervisor(obstacles=[ball], link_radius=clearance, swept=False, geometry="skeleton")
    missed, _, _ = sparse(None, tmp_path, points, plant=plant)
    assert missed.completed
    log, path, drv = sparse(
        None,
        tmp_path,
        Supervisor(obstacles=[ball], link_radius=clearance, geometry="skeleton"),
        plant=KinematicPuma(0.0, random_state=1),
        at=K,
    )
    check_stop(log, path, drv, "collision", K)
    assert np.allclose(log.rejected_setpoint, b) and "of the way" in log.stop_message


def test_the_swept_check_stops_the_dynamic_arm_before_contact(tmp_path):
    ball, a, b = thin_sphere()
    clearance = 0.02

    def closest(plant):
        return min(
            ball.signed_distance(arm_points(q)[0]).min() for tr in plant.trace for q in tr[::5]
        )

    hit = DynamicPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3)
    sparse(
        None,
        tmp_path,
        Supervisor(obstacles=[ball], link_radius=clearance, swept=False, geometry="skeleton"),
        plant=hit,
    )
    assert closest(hit) < 0  # without the sweep the arm goes through the ball
    safe = DynamicPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3)
    log, path, drv = sparse(
        None,
        tmp_path,
        Supervisor(obstacles=[ball], link_radius=clearance, geometry="skeleton"),
        plant=safe,
        at=K,
    )
    check_stop(log, path, drv, "collision", K)
    assert closest(safe) > 0  # stopped before contact


# ---------------------------------------------------------------------------- payload
def test_a_ten_kg_payload_is_reported_and_stopped_by_the_tracking_bound(tmp_path):
    spy = FaultDriver(DynamicPuma(payload_kg=10.0, q0=EIGHT.cycle[0], settle_time=0.3))
    free = reproduce(Replay(EIGHT.cycle), spy, Replay(EIGHT.cycle).start(), 8, Supervisor())
    commanded = np.array([sp for _, sp in spy.sent])  # start, then one per step
    got = np.array([m.q for m in spy.readings])
    err = np.abs(got - commanded).max(axis=1)  # row 0: the start
    assert free.completed and "largest tracking error" in free.stop_message
    assert free.meta["max_tracking_error_seen"] == pytest.approx(err.max())
    assert np.rad2deg(err.max()) > 1.0  # the end of each move
    # the rule also judges the following error of every tick (the readings' error_peak)
    ticks = np.array([m.error_peak.max() for m in spy.readings[1:]])
    assert free.meta["max_following_error_seen"] == pytest.approx(ticks.max())
    err = np.maximum(err, np.r_[0.0, ticks])
    bound = 0.5 * err.max()
    first = int(np.flatnonzero(err > bound)[0])  # reading `first`: step first - 1
    plant = DynamicPuma(payload_kg=10.0, q0=EIGHT.cycle[0], settle_time=0.3)
    log, path, drv = sparse(
        None, tmp_path, Supervisor(max_tracking_error=bound), plant=plant, at=first
    )
    check_stop(log, path, drv, "tracking", max(0, first - 1))
    nominal = DynamicPuma(q0=EIGHT.cycle[0], settle_time=0.3)
    ok, _, _ = sparse(None, tmp_path, Supervisor(max_tracking_error=bound), plant=nominal)
    assert ok.completed  # boundary: the nominal arm keeps within the same bound


# ---------------------------------------------------------------------------- model faults, hold
def test_a_nan_setpoint_is_never_sent(tmp_path):
    class Nan(Replay):
        calls = 0

        def predict_next(self, history):
            self.calls += 1
            sp = super().predict_next(history)
            return sp * np.nan if self.calls == K + 1 else sp

    log, path, drv = sparse(None, tmp_path, model=Nan(EIGHT.cycle), at=K)
    check_stop(log, path, drv, "invalid_setpoint", K)


def test_a_model_that_raises_is_a_stop(tmp_path):
    class Boom(Replay):
        calls = 0

        def predict_next(self, history):
            self.calls += 1
            if self.calls == K + 1:
                raise ZeroDivisionError("model bug")
            return super().predict_next(history)

    log, path, drv = sparse(None, tmp_path, model=Boom(EIGHT.cycle), at=K)
    check_stop(log, path, drv, "model_error", K)


def test_a_hold_that_fails_still_writes_the_log(tmp_path):
    class NoHold(KinematicPuma):
        def hold(self, setpoint):
            raise RuntimeError("brakes offline")

    log, path, drv = sparse(lambda d, m: None, tmp_path, plant=NoHold(0.5, random_state=1))
    assert (
        log.stop_reason == "feedback_timeout"
        and "holding the last safe setpoint failed" in log.stop_message
    )
    assert np.all(np.isnan(log.held_setpoint))
    from vqtam.robot import read_log

    assert read_log(path).stop_step == K


# ---------------------------------------------------------------------------- generated garbage
GARBAGE = st.one_of(
    st.none(),
    st.text(max_size=8),
    st.integers(),
    st.floats(allow_nan=True),
    st.lists(st.one_of(st.floats(allow_nan=True), st.text(max_size=3), st.none()), max_size=8),
    st.dictionaries(st.text(max_size=3), st.floats(), max_size=3),
    st.builds(
        lambda n, bad: np.where(np.arange(n) == 0, bad, 0.1),
        st.integers(0, 9),
        st.sampled_from([np.nan, np.inf, -np.inf, 1e300]),
    ),
)


@settings(max_examples=40, deadline=None)
@given(
    q=GARBAGE,
    ts=st.one_of(st.floats(allow_nan=True), st.text(max_size=3), st.none()),
    wrap=st.booleans(),
    k=st.integers(0, 6),
)
def test_any_garbage_reading_is_a_stop_with_a_hold_and_a_log(tmp_path_factory, q, ts, wrap, k):
    tmp = tmp_path_factory.mktemp("garbage")
    reading = Measurement(q, ts) if wrap else q

    log, path, drv = sparse(lambda d, m: reading, tmp, at=k + 1)
    # garbage is invalid; a huge finite joint is out of its limits; a well-formed reading that
    # repeats (the generator makes a few) is stale or frozen one step later
    assert log.stop_reason in (
        "invalid_measurement",
        "feedback_timeout",
        "joint_limit",
        "stale_measurement",
        "frozen_measurement",
        "speed",
        "velocity",
    ), log.stop_message
    assert log.stop_step in (k, k + 1)
    check_stop(log, path, drv, log.stop_reason, log.stop_step, after=log.stop_step - k)


def test_a_plant_that_stops_the_arm_itself_names_its_reason(tmp_path):
    # e.g. the MuJoCo plant's per-physics-step collision check raises with stop_reason
    class Tripped(RuntimeError):
        stop_reason = "collision"

    class Guarded(KinematicPuma):
        def command(self, setpoint):
            if self.n_commands == K + 1:
                self.n_commands += 1
                raise Tripped("link 3 within 1 mm of sphere:0.5,0,0.3,0.02 at physics step 412")
            super().command(setpoint)

    log, path, drv = sparse(None, tmp_path, plant=Guarded(0.5, random_state=1))
    check_stop(log, path, drv, "collision", K)
    assert "physics step 412" in log.stop_message
