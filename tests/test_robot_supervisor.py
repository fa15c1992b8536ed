"""Fault injection for every supervisor rule, through the closed loop.

Each fault is injected at step K of a reproduction of the vertical eight. The test checks that
the loop stops at that step (the faulty setpoint is never sent, no setpoint follows a faulty
measurement), with the rule's reason, holds the last safe setpoint, and that the log written to
disk holds exactly the steps before the stop.
"""

import time

import numpy as np
import pytest

import vqtam
from vqtam.robot import (
    STOP_REASONS,
    KinematicPuma,
    Measurement,
    Supervisor,
    get_eight,
    read_log,
    reproduce,
    teach,
)
from vqtam.robot.files import journal_path

pytestmark = pytest.mark.kernels  # the loop drives the model's compiled fast path

EIGHT = get_eight("vertical_gerono")
K = 2  # the step at which faults are injected (it aims at state 3, a lobe state)
DEG = np.pi / 180


@pytest.fixture(scope="module")
def model():
    taught = teach(KinematicPuma(0.5, random_state=0), EIGHT.joints)
    return vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)


class FaultyPlant(KinematicPuma):
    """A kinematic PUMA whose measurement at loop step K can be made faulty."""

    def __init__(self, fault=None, **kwargs):
        super().__init__(0.5, random_state=1, **kwargs)
        self.fault = fault
        self.commands = []

    @property
    def step(self):  # command 0 moves to the start; command k + 1 is step k
        return len(self.commands) - 2

    def command(self, setpoint):
        self.commands.append(np.array(setpoint, dtype=float))
        super().command(setpoint)

    def read(self, timeout=None):
        m = super().read()
        if self.step != K or self.fault is None:
            return m
        return self.fault(self, m)


class FaultyModel:
    """Wraps a TrajectoryModel (through predict_next); corrupts the prediction of step K."""

    def __init__(self, inner, corrupt):
        self.inner, self.corrupt, self.calls = inner, corrupt, 0
        self.memory, self.n_dims_ = inner.memory, inner.n_dims_
        self.training_sequences_, self.cyclic_ = inner.training_sequences_, inner.cyclic_
        self.start_histories_ = inner.start_histories_

    def predict_next(self, history):
        sp = self.inner.predict_next(history)
        self.calls += 1
        return self.corrupt(sp) if self.calls == K + 1 else sp


def run(model, plant, tmp_path, supervisor=None, n_steps=8):
    path = tmp_path / "log.csv"
    sup = supervisor or Supervisor()
    log = reproduce(model, plant, model.start_histories_[0], n_steps, sup, log_path=path)
    return log, path


def check_stop(log, path, plant, reason, stop_step, sent_faulty):
    assert log.stop_reason == reason, log.stop_message
    assert log.stop_step == stop_step and log.n_steps == stop_step
    # within one step: start + the steps' commands (+ the faulty one if it had been sent)
    # + the hold; nothing else reached the plant
    assert len(plant.commands) == 1 + stop_step + int(sent_faulty) + 1
    # the last safe setpoint is held
    assert np.array_equal(plant.commands[-1], log.held_setpoint)
    assert np.array_equal(log.held_setpoint, log.setpoints[-1])
    # the log on disk holds every step before the stop, nothing more, and says why
    disk = read_log(path)
    assert disk.stop_reason == reason and disk.stop_step == stop_step
    assert np.array_equal(disk.setpoints, log.setpoints)
    assert np.array_equal(disk.measured, log.measured)
    assert np.array_equal(disk.ee_positions, log.ee_positions)
    assert not journal_path(path).exists()


# ---------------------------------------------------------------------------- feedback
def test_no_measurement_is_a_feedback_timeout(model, tmp_path):
    plant = FaultyPlant(lambda p, m: None)
    log, path = run(model, plant, tmp_path)
    check_stop(log, path, plant, "feedback_timeout", K, sent_faulty=True)


def test_a_slow_measurement_is_a_feedback_timeout(model, tmp_path):
    def slow(plant, m):
        time.sleep(0.06)
        return m

    plant = FaultyPlant(slow)
    log, path = run(model, plant, tmp_path, Supervisor(timeout=0.03))
    check_stop(log, path, plant, "feedback_timeout", K, sent_faulty=True)
    assert "above the timeout 0.03 s" in log.stop_message


def test_a_stale_timestamp_stops(model, tmp_path):
    plant = FaultyPlant(lambda p, m: Measurement(m.q, m.timestamp - p.period))
    log, path = run(model, plant, tmp_path)
    check_stop(log, path, plant, "stale_measurement", K, sent_faulty=True)


@pytest.mark.parametrize(
    "corrupt",
    [
        lambda q: np.where(np.arange(6) == 2, np.nan, q),
        lambda q: q[:5],
    ],
    ids=["nan", "wrong-length"],
)
def test_an_invalid_measurement_stops(model, tmp_path, corrupt):
    plant = FaultyPlant(lambda p, m: Measurement(corrupt(m.q), m.timestamp))
    log, path = run(model, plant, tmp_path)
    check_stop(log, path, plant, "invalid_measurement", K, sent_faulty=True)


def test_no_supervisor_still_stops_on_missing_feedback(model, tmp_path):
    plant = FaultyPlant(lambda p, m: Measurement(np.full(6, np.nan), m.timestamp))
    path = tmp_path / "log.npz"
    log = reproduce(model, plant, model.start_histories_[0], 8, None, log_path=path)
    check_stop(log, path, plant, "invalid_measurement", K, sent_faulty=True)


# ---------------------------------------------------------------------------- limits
def test_a_measurement_near_a_joint_limit_stops(model, tmp_path):
    hi = KinematicPuma().qlim[1]

    def at_limit(plant, m):
        q = m.q.copy()
        q[4] = hi[4] - 1.0 * DEG  # inside the limit, inside the 2 deg margin
        return Measurement(q, m.timestamp)

    plant = FaultyPlant(at_limit)
    log, path = run(model, plant, tmp_path)
    check_stop(log, path, plant, "joint_limit", K, sent_faulty=True)
    assert log.stop_message.startswith("measured joint 5")


def test_a_setpoint_near_a_joint_limit_is_not_sent(model, tmp_path):
    lo = KinematicPuma().qlim[0]

    def near_limit(sp):
        sp = sp.copy()
        sp[2] = lo[2] + 1.0 * DEG
        return sp

    plant = FaultyPlant()
    sick = FaultyModel(model, near_limit)
    log, path = run(sick, plant, tmp_path, Supervisor(max_joint_step=None))
    check_stop(log, path, plant, "joint_limit", K, sent_faulty=False)
    assert log.stop_message.startswith("setpoint joint 3")
    assert log.rejected_setpoint[2] == pytest.approx(lo[2] + 1.0 * DEG)


# ---------------------------------------------------------------------------- model faults
def test_a_nan_setpoint_is_not_sent(model, tmp_path):
    plant = FaultyPlant()
    log, path = run(FaultyModel(model, lambda sp: sp * np.nan), plant, tmp_path)
    check_stop(log, path, plant, "invalid_setpoint", K, sent_faulty=False)


def test_a_jump_above_the_velocity_bound_is_not_sent(model, tmp_path):
    plant = FaultyPlant()
    sick = FaultyModel(model, lambda sp: sp + np.where(np.arange(6) == 0, 40 * DEG, 0.0))
    sup = Supervisor()
    log, path = run(sick, plant, tmp_path, sup)
    check_stop(log, path, plant, "velocity", K, sent_faulty=False)
    # the automatic bound: 1.5 x the largest training step + 2 deg, per joint
    seq = model.training_sequences_[0]
    steps = np.abs(np.diff(np.vstack([seq, seq[:1]]), axis=0)).max(axis=0)
    assert np.allclose(sup.max_joint_step_, 1.5 * steps + 2 * DEG)
    # the model followed without the fault never trips it
    log2, _ = run(model, FaultyPlant(), tmp_path, Supervisor(), n_steps=16)
    assert log2.completed


# ---------------------------------------------------------------------------- collisions
def test_a_setpoint_in_collision_is_not_sent(model, tmp_path):
    # a small ball around the tool position of state K + 1, the one step K aims at
    ball = "sphere:{:.6f},{:.6f},{:.6f},0.03".format(*EIGHT.points[K + 1])
    sup = Supervisor(obstacles=[ball], link_radius=0.02, geometry="skeleton")
    plant = FaultyPlant()
    log, path = run(model, plant, tmp_path, sup)
    check_stop(log, path, plant, "collision", K, sent_faulty=False)
    assert log.stop_message.startswith("setpoint: tool")


def test_a_measured_collision_stops(model, tmp_path):
    # the arm is measured 25 deg lower at the shoulder: the tool is below the floor's clearance
    def sagging(plant, m):
        return Measurement(m.q + np.array([0, -25 * DEG, 0, 0, 0, 0]), m.timestamp)

    sup = Supervisor(obstacles=["floor:z=0.2"], max_joint_step=None, geometry="skeleton")
    plant = FaultyPlant(sagging)
    log, path = run(model, plant, tmp_path, sup)
    check_stop(log, path, plant, "collision", K, sent_faulty=True)
    assert log.stop_message.startswith("measured arm: tool")
    assert "floor:z=0.2" in log.stop_message


# ---------------------------------------------------------------------------- novelty
def test_a_state_far_from_anything_learned_stops_before_the_next_setpoint(model, tmp_path):
    def pushed(plant, m):  # the arm is pushed 12 deg away at the waist
        return Measurement(m.q + np.array([12 * DEG, 0, 0, 0, 0, 0]), m.timestamp)

    sup = Supervisor(max_joint_step=None)
    plant = FaultyPlant(pushed)
    log, path = run(model, plant, tmp_path, sup)
    # the pushed measurement is within the limits and is logged (row K); the novelty rule
    # stops the next prediction from being sent: no setpoint follows the fault
    assert log.stop_reason == "novelty"
    assert log.stop_step == K + 1 and log.n_steps == K + 1
    assert len(plant.commands) == 1 + (K + 1) + 1
    assert np.array_equal(plant.commands[-1], log.setpoints[-1])
    disk = read_log(path)
    assert disk.stop_reason == "novelty" and disk.n_steps == K + 1
    qe = model.estimator_.quantization_error_
    assert sup.novelty_threshold_ == pytest.approx(3.0 * qe + 5 * DEG)


def test_fast_path_novelty_equals_model_novelty(model):
    from vqtam.robot.loop.closed import _FastStepper, _stepper

    rng = np.random.default_rng(0)
    h = model.start_histories_[0] + rng.normal(0, 0.05, (2, 6))
    assert isinstance(_stepper(model, h, need_novelty=True), _FastStepper)
    stepper = _FastStepper(model.fast_path(), h, need_novelty=True)
    sp, nov = stepper.first()
    assert np.array_equal(sp, model.predict_next(h))
    assert nov == pytest.approx(model.novelty(h), rel=1e-12)
    m = h[-1] + 0.01
    sp, nov = stepper.next(m)
    h2 = np.vstack([h[1:], m])
    assert np.array_equal(sp, model.predict_next(h2))
    assert nov == pytest.approx(model.novelty(h2), rel=1e-12)


# ---------------------------------------------------------------------------- the start
def test_a_faulty_start_stops_before_any_step(model, tmp_path):
    class DeadPlant(FaultyPlant):
        def read(self, timeout=None):
            return None

    plant = DeadPlant()
    log, path = run(model, plant, tmp_path)
    assert log.stop_reason == "feedback_timeout" and log.n_steps == 0
    assert log.stop_message.startswith("at the start")
    assert read_log(path).n_steps == 0


# ---------------------------------------------------------------------------- parameters
def test_every_rule_has_a_documented_reason():
    for reason in (
        "feedback_timeout",
        "stale_measurement",
        "invalid_measurement",
        "invalid_setpoint",
        "joint_limit",
        "collision",
        "velocity",
        "novelty",
        "completed",
        "plant_error",
        "model_error",
        "interrupted",
    ):
        assert reason in STOP_REASONS


def test_bad_supervisor_parameters():
    with pytest.raises(ValueError, match="unknown obstacle spec 'wall:1'"):
        Supervisor(obstacles=["wall:1"])
    with pytest.raises(ValueError, match="timeout must be a finite number in"):
        Supervisor(timeout=0)
    with pytest.raises(ValueError, match="max_joint_step must be a positive number"):
        Supervisor(max_joint_step=-1.0)
    with pytest.raises(ValueError, match="max_joint_step must be a number, 'auto' or None"):
        Supervisor(max_joint_step="fast")
    with pytest.raises(ValueError, match="novelty_threshold must be a number, 'auto' or None"):
        Supervisor(novelty_threshold="high")


def test_explicit_thresholds_and_rules_off(model):
    sup = Supervisor(max_joint_step=0.1, novelty_threshold=0.5, limit_margin=None)
    sup.reset(KinematicPuma(), model, EIGHT.joints[0], None)
    assert np.array_equal(sup.max_joint_step_, np.full(6, 0.1))
    assert sup.novelty_threshold_ == 0.5 and sup.qlim_ is None
    off = Supervisor.feedback_only()
    off.reset(KinematicPuma(), model, EIGHT.joints[0], None)
    assert off.max_joint_step_ is None and off.novelty_threshold_ is None
    assert off.check_setpoint(EIGHT.joints[0] + 1.0) is None  # no limits, no velocity
