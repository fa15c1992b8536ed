"""The supervisor's new rules in isolation: the swept collision check (compiled skeleton, the
sweep bound), the read watchdog, speed limits, the frozen-measurement and tracking rules, each at
its boundary (a case built to pass and one built to fail), on generated cases."""

import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.robot import KinematicPuma, Measurement, Supervisor
from vqtam.robot.loop.watchdog import ReadWatchdog
from vqtam.robot.plants.kinematics import arm_points, ee_positions, frame_origins, puma560
from vqtam.robot.plants.obstacles import Box, Floor, Sphere
from vqtam.robot.safety.collision import ArmSkeleton, _dh_origins

DEG = np.pi / 180
ROBOT = puma560()


def random_q(rng):
    lo, hi = ROBOT.qlim
    return rng.uniform(lo * 0.8, hi * 0.8)


def skeleton_points(sk, q):
    out = np.empty((8, 3))
    _dh_origins(np.asarray(q, dtype=float), *sk._dh, out)
    return sk.weights @ out


# ---------------------------------------------------------------------------- skeleton
@pytest.mark.kernels
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_the_compiled_skeleton_is_the_toolboxs(seed):
    rng = np.random.default_rng(seed)
    sk = ArmSkeleton(ROBOT, 4, [Floor(0.0)], 0.05)
    assert sk.compiled
    q = random_q(rng)
    out = np.empty((8, 3))
    _dh_origins(q, *sk._dh, out)
    assert np.allclose(out[:7], frame_origins(q, ROBOT), rtol=0, atol=1e-12)
    assert np.allclose(out[7], ee_positions(q, ROBOT), rtol=0, atol=1e-12)
    pts, labels = arm_points(q, ROBOT, 4)
    assert np.allclose(sk.weights @ out, pts, rtol=0, atol=1e-12)
    assert sk.labels == labels


@pytest.mark.kernels
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_compiled_and_toolbox_sweeps_agree(seed):
    rng = np.random.default_rng(seed)
    obstacles = [
        Sphere(tuple(rng.uniform([-0.8, -0.8, 0.0], [0.8, 0.8, 1.2])), rng.uniform(0.02, 0.2)),
        Box(tuple(rng.uniform(-0.8, 0.3, 3)), tuple(rng.uniform(0.4, 1.0, 3))),
        Floor(rng.uniform(-0.2, 0.5)),
    ]
    fast = ArmSkeleton(ROBOT, 4, obstacles, 0.05)
    slow = ArmSkeleton(ROBOT, 4, obstacles, 0.05)
    slow.compiled = False
    qa, qb = random_q(rng), random_q(rng)
    a, b = fast.sweep(qa, qb, 0.05), slow.sweep(qa, qb, 0.05)
    assert (a is None) == (b is None)
    if a is not None:
        assert a.s == b.s and a.label == b.label and a.obstacle == b.obstacle
        assert a.distance == pytest.approx(b.distance, abs=1e-9)


@pytest.mark.kernels
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.01, 0.1))
def test_no_arm_point_moves_more_than_the_spacing_between_checked_configurations(seed, spacing):
    rng = np.random.default_rng(seed)
    sk = ArmSkeleton(ROBOT, 4, [Floor(-10.0)], 0.05)
    qa, qb = random_q(rng), random_q(rng)
    n = sk.n_sweep(qa, qb, spacing)
    fine = np.linspace(0.0, 1.0, 4 * n + 1)
    pts = np.array([skeleton_points(sk, qa + s * (qb - qa)) for s in fine])
    # every configuration between two checked ones is within `spacing` of the nearer one
    for i in range(len(fine)):
        nearest = round(fine[i] * n) * 4
        assert np.linalg.norm(pts[i] - pts[nearest], axis=1).max() <= spacing


@pytest.mark.kernels
@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_the_sweep_stops_at_half_the_clearance_and_never_below_the_clearance(seed):
    # boundary both ways on a generated segment and ball: the true closest approach d of the
    # arm to the ball along the segment (fine sampling that contains the sweep's own samples);
    # clearance just below d never stops, clearance just above 2 d always stops
    rng = np.random.default_rng(seed)
    qa = random_q(rng)
    qb = qa + rng.uniform(-0.5, 0.5, 6)
    qb = np.clip(qb, *ROBOT.qlim)
    s_star = rng.uniform(0.2, 0.8)
    tool = skeleton_points(ArmSkeleton(ROBOT, 4, [Floor(-9)], 1), qa + s_star * (qb - qa))[-1]
    ball = Sphere(tuple(tool + np.array([0.0, 0.0, 0.12])), 0.01)
    probe = ArmSkeleton(ROBOT, 4, [ball], 0.05)

    def closest(clearance):
        n = probe.n_sweep(qa, qb, clearance)
        fine = np.linspace(0.0, 1.0, 16 * n + 1)[1:]
        return min(
            ball.signed_distance(skeleton_points(probe, qa + s * (qb - qa))).min() for s in fine
        )

    d = closest(0.05)
    if d <= 0.002:
        return  # the generated ball sits on the arm: nothing to bound
    low = 0.999 * closest(0.999 * d)
    assert ArmSkeleton(ROBOT, 4, [ball], low).sweep(qa, qb, low) is None
    high = 2.001 * d
    assert ArmSkeleton(ROBOT, 4, [ball], high).sweep(qa, qb, high) is not None


# ---------------------------------------------------------------------------- watchdog
class Stub:
    def __init__(self, answer=None, delay=0.0, error=None):
        self.answer, self.delay, self.error = answer, delay, error
        self.gate = threading.Event()
        self.calls = 0

    def read(self, timeout=None):
        self.calls += 1
        if self.delay == "forever":
            self.gate.wait(10.0)
        else:
            time.sleep(self.delay)
        if self.error:
            raise self.error
        return self.answer


def test_the_watchdog_passes_a_timely_answer_and_the_drivers_error():
    w = ReadWatchdog(Stub("m"), 0.5)
    assert w.read() == (True, "m") and w.read() == (True, "m")
    w.close()
    w = ReadWatchdog(Stub(error=OSError("bus off")), 0.5)
    with pytest.raises(OSError, match="bus off"):
        w.read()
    w.close()


def test_the_watchdog_cuts_off_a_blocked_read_at_its_deadline_and_never_reads_again():
    stub = Stub(delay="forever")
    w = ReadWatchdog(stub, 0.05)
    t0 = time.perf_counter()
    assert w.read() == (False, None)
    elapsed = time.perf_counter() - t0
    assert w.deadline <= elapsed < w.deadline + 0.5
    assert w.read() == (False, None) and stub.calls == 1  # expired: no second read
    stub.gate.set()
    w.close()


def test_a_read_just_inside_the_deadline_is_not_cut_off():
    w = ReadWatchdog(Stub("m", delay=0.02), 0.1)
    assert w.read() == (True, "m")
    w.close()


def test_without_a_timeout_the_read_is_a_direct_call():
    stub = Stub("m")
    w = ReadWatchdog(stub, None)
    assert w.read() == (True, "m") and w._thread is None


# ---------------------------------------------------------------------------- rules
class Model:
    memory = 1


def fresh(**kw):
    sup = Supervisor(timeout=None, max_joint_step=None, novelty_threshold=None, **kw)
    plant = KinematicPuma(0.0)
    q0 = np.array(plant.read().q)
    sup.reset(plant, Model(), q0, None, period=1e-3)
    assert sup.check_measurement(Measurement(q0, 0.0)) is None
    return sup, q0


@pytest.mark.parametrize("over", [False, True])
def test_the_frozen_rule_at_its_motion_boundary(over):
    sup, q0 = fresh(frozen_motion=1.0 * DEG, max_joint_speed=None)
    step = (1.0 + (1e-6 if over else -1e-6)) * DEG
    sp = q0 + step * (np.arange(6) == 1)
    assert sup.check_setpoint(sp) is None
    stop = sup.check_measurement(Measurement(q0.copy(), 1.0))
    assert (stop is not None and stop.reason == "frozen_measurement") == over


def test_the_frozen_rule_counts_readings():
    sup, q0 = fresh(frozen_readings=3, max_joint_speed=None)
    sp = q0.copy()
    reasons = []
    for k in range(1, 5):
        sp = sp + 0.2 * DEG
        assert sup.check_setpoint(sp) is None
        stop = sup.check_measurement(Measurement(q0.copy(), float(k)))
        reasons.append(None if stop is None else stop.reason)
    # a stop does not accept the reading, so the count stays at the bound
    assert reasons == [None, None, "frozen_measurement", "frozen_measurement"]


@pytest.mark.parametrize("over", [False, True])
def test_the_speed_rule_at_its_boundary(over):
    limit = 100 * DEG
    sup, q0 = fresh(max_joint_speed=limit, frozen_readings=None)
    step = limit * 1e-3 * (1.001 if over else 0.999)
    stop = sup.check_setpoint(q0 + step * (np.arange(6) == 2))
    assert (stop is not None and stop.reason == "speed") == over
    sup, q0 = fresh(max_joint_speed=limit, frozen_readings=None)
    qd = np.full(6, limit * (1.001 if over else 0.999))
    stop = sup.check_measurement(Measurement(q0 + 1e-6, 1e-3, qd))
    assert (stop is not None and stop.reason == "speed") == over


@pytest.mark.parametrize("over", [False, True])
def test_the_tracking_rule_at_its_boundary(over):
    sup, q0 = fresh(max_tracking_error=1.0 * DEG, frozen_readings=None, max_joint_speed=None)
    off = (1.0 + (1e-6 if over else -1e-6)) * DEG
    stop = sup.check_measurement(Measurement(q0 + off * (np.arange(6) == 4), 1.0))
    assert (stop is not None and stop.reason == "tracking") == over
    assert sup.max_tracking_error_seen_ == pytest.approx(off)


def test_auto_speed_limits_come_from_the_plant_or_its_model():
    class Fast(KinematicPuma):
        qd_max = np.full(6, 2.0)

    sup = Supervisor(obstacles=())
    sup.reset(Fast(0.0), Model(), np.zeros(6), None)
    assert np.array_equal(sup.max_joint_speed_, np.full(6, 2.0))
    sup.reset(KinematicPuma(0.0), Model(), np.zeros(6), None)
    assert sup.max_joint_speed_ is None  # the toolbox's PUMA has no qdlim
    assert Supervisor.feedback_only().frozen_readings is None


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"max_joint_speed": "fast"}, "max_joint_speed"),
        ({"max_joint_speed": -1.0}, "max_joint_speed"),
        ({"frozen_readings": 0}, "frozen_readings"),
        ({"sweep_spacing": 0.0}, "sweep_spacing"),
        ({"max_tracking_error": -1.0}, "max_tracking_error"),
        ({"frozen_motion": -1.0}, "frozen_motion"),
    ],
)
def test_bad_new_parameters_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        Supervisor(**kw)


@pytest.mark.kernels
def test_an_arm_with_a_tool_offset_gets_the_same_answers_compiled_or_not():
    from roboticstoolbox.models.DH import Panda

    panda = Panda()
    rng = np.random.default_rng(3)
    ball = [Sphere((0.4, 0.1, 0.4), 0.1), Floor(0.05)]
    fast = ArmSkeleton(panda, 4, ball, 0.05)
    slow = ArmSkeleton(panda, 4, ball, 0.05)
    slow.compiled = False
    assert fast.reach.shape == (7,)
    for _ in range(10):
        lo, hi = panda.qlim
        qa, qb = rng.uniform(lo, hi), rng.uniform(lo, hi)
        a, b = fast.sweep(qa, qb, 0.05), slow.sweep(qa, qb, 0.05)
        assert (a is None) == (b is None)
        if a is not None:
            assert a.s == b.s and a.label == b.label
