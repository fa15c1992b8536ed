"""The dynamic PUMA 560: the toolbox's dynamics, the controllers, the parametric changes."""

import numpy as np
import pytest

from vqtam.robot import DynamicPuma, perturbed_puma560
from vqtam.robot.plants.dynamic import _InverseDynamics
from vqtam.robot.plants.kinematics import new_puma560
from vqtam.robot.plants.quintic_move import quintic_reference

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("friction", [False, True])
def test_inverse_dynamics_equals_the_toolbox(friction):
    robot = perturbed_puma560(payload_kg=1.5, mass_error_pct=10, friction=friction)
    inv = _InverseDynamics(robot)
    assert inv._fast  # the C path is in use (and was checked against rne when built)
    for _ in range(5):
        q, qd, qdd = RNG.uniform(-1, 1, (3, 6))
        assert np.allclose(inv.tau(q, qd, qdd), robot.rne(q, qd, qdd), atol=1e-10)
        assert np.allclose(inv.inertia(q), robot.inertia(q), atol=1e-10)


def test_one_integration_step_uses_the_toolbox_forward_dynamics():
    # solve(M, tau - rne(q, qd, 0)) is the toolbox's accel(q, qd, tau)
    robot = perturbed_puma560(payload_kg=2.0)
    inv = _InverseDynamics(robot)
    q, qd, tau = RNG.uniform(-1, 1, (3, 6))
    qdd = np.linalg.solve(inv.inertia(q), tau - inv.tau(q, qd, np.zeros(6)))
    assert np.allclose(qdd, robot.accel(q, qd, tau), atol=1e-9)


def test_payload_reaches_the_dynamics_with_and_without_friction():
    # guards the toolbox quirk: after nofriction() the copy's ee_links are the old links
    q = np.array(new_puma560().qn)
    ref = new_puma560()
    ref.payload(2.0)
    expected = ref.gravload(q)
    for friction in (False, True):
        robot = perturbed_puma560(payload_kg=2.0, friction=friction)
        assert np.allclose(robot.gravload(q), expected, atol=1e-9)
    assert not np.allclose(perturbed_puma560().gravload(q), expected)


def test_mass_error_scales_gravity():
    q = np.array(new_puma560().qn)
    g0 = perturbed_puma560().gravload(q)
    g1 = perturbed_puma560(mass_error_pct=20).gravload(q)
    assert np.allclose(g1, 1.2 * g0, atol=1e-9)


def test_exact_model_holds_still_without_feedback():
    # computed torque with a perfect model and zero gains cancels the dynamics exactly
    p = DynamicPuma(gains=(0.0, 0.0), settle_time=0.2)
    q0 = p.read().q
    p.command(q0)
    m = p.read()
    assert np.abs(m.q - q0).max() < 1e-12 and np.abs(m.qd).max() < 1e-12
    assert m.timestamp == pytest.approx(0.2)


@pytest.mark.parametrize("controller", ["computed_torque", "pd_gravity"])
def test_reaches_the_setpoint_within_the_settling_time(controller):
    p = DynamicPuma(payload_kg=2.0, controller=controller, settle_time=0.8)
    sp = p.read().q + np.deg2rad([20, -15, 20, 25, -20, 30])
    p.command(sp)
    m = p.read()
    assert np.rad2deg(np.abs(m.q - sp).max()) < 0.6  # steady-state error of the payload
    assert np.abs(m.qd).max() < np.deg2rad(1.0)
    nominal = DynamicPuma(controller=controller, settle_time=0.8)
    nominal.command(sp)
    assert np.abs(nominal.read().q - sp).max() < np.abs(m.q - sp).max()  # the change shows


def test_friction_adds_tracking_error():
    sp = np.array(new_puma560().qn) + np.deg2rad([20, -15, 20, 25, -20, 30])
    errs = []
    for friction in (False, True):
        p = DynamicPuma(friction=friction, settle_time=0.6)
        p.command(sp)
        errs.append(np.abs(p.read().q - sp).max())
    assert errs[1] > errs[0] + np.deg2rad(0.05)


def test_dense_mode_one_control_step_per_command_and_trace():
    p = DynamicPuma(settle_time=1e-3, record=True)
    q = p.read().q
    for k in range(1, 51):
        p.command(q + np.deg2rad(0.02) * k)
    assert p.sim_time == pytest.approx(0.05)
    assert len(p.trace) == 50 and p.trace[0].shape == (1, 6)
    assert p.realtime_factor > 0


def test_divergence_is_an_error_not_garbage():
    # torque_limits=None: the motors' limits would keep it bounded (next test)
    p = DynamicPuma(gains=(1e9, 0.0), settle_time=0.05, torque_limits=None)
    with pytest.raises(FloatingPointError, match="diverged"):
        p.command(p.read().q + 0.1)


def test_the_torque_limits_keep_absurd_gains_from_diverging():
    p = DynamicPuma(gains=(1e9, 0.0), settle_time=0.05)
    p.command(p.read().q + 0.1)
    assert p.saturated_steps == p.n_steps == 50


def test_bad_parameters():
    with pytest.raises(ValueError, match="controller must be one of 'computed_torque'"):
        DynamicPuma(controller="bang-bang")
    with pytest.raises(ValueError, match="settle_time must be at least dt"):
        DynamicPuma(settle_time=1e-4)
    with pytest.raises(ValueError, match="payload_kg"):
        DynamicPuma(payload_kg=-1)
    with pytest.raises(ValueError, match=r"gains must be a pair"):
        DynamicPuma(gains=3.0)
    with pytest.raises(ValueError, match="outside its limits"):
        DynamicPuma().command(np.array([0, 0, 2.0, 0, 0, 0]))


# ---------------------------------------------------------------------------- track (1 kHz)
def test_track_of_commands_own_reference_is_command():
    # oracle: command() plans a quintic and tracks it; track() given that very reference
    # must end in the same state, bit for bit
    sp = np.array(new_puma560().qn) + np.deg2rad([10, -8, 12, 5, -6, 9])
    a = DynamicPuma(payload_kg=1.0, settle_time=0.2)
    b = DynamicPuma(payload_kg=1.0, settle_time=0.2)
    a.command(sp)
    b.track(*quintic_reference(b.read().q, sp, 200, 140, b.dt))
    ma, mb = a.read(), b.read()
    assert np.array_equal(ma.q, mb.q) and np.array_equal(ma.qd, mb.qd)
    assert ma.timestamp == mb.timestamp == pytest.approx(0.2)


def test_track_one_tick_without_feedforward_is_command_of_one_tick():
    a = DynamicPuma(settle_time=1e-3)
    b = DynamicPuma()
    q = a.read().q
    for k in range(1, 21):
        sp = q + np.deg2rad(0.05) * k
        a.command(sp)
        b.track(sp)
    assert np.array_equal(a.read().q, b.read().q)
    assert b.sim_time == pytest.approx(0.02)


def test_track_with_feedforward_follows_a_fast_reference():
    # the toolbox's jtraj with its own velocity and acceleration as feedforward: the exact
    # model follows it within a tick or so; without feedforward the arm barely starts
    from roboticstoolbox import jtraj

    q0 = np.array(new_puma560().qn)
    tr = jtraj(q0, q0 + np.deg2rad([20, -15, 20, 25, -20, 30]), np.arange(1, 101) * 1e-3)
    errs = []
    for ff in (True, False):
        # torque_limits=None: 560 deg/s in 0.1 s is far beyond the PUMA's motors
        p = DynamicPuma(record=True, torque_limits=None)
        p.track(tr.q, tr.qd if ff else None, tr.qdd if ff else None)
        errs.append(np.rad2deg(np.abs(p.trace[-1] - tr.q).max()))
        assert len(p.trace[-1]) == 100 and p.sim_time == pytest.approx(0.1)
    assert errs[0] < 1.0 and errs[1] > 10.0  # measured: 0.75 and 20.7 deg (peak 560 deg/s)


def test_track_rejects_bad_references():
    p = DynamicPuma()
    q = p.read().q
    with pytest.raises(ValueError, match=r"q_ref must have shape \(n_ticks, 6\)"):
        p.track(np.zeros((3, 5)))
    bad = np.tile(q, (4, 1))
    bad[2, 2] = 4.0
    with pytest.raises(ValueError, match="q_ref row 2 joint 3 .* outside its limits"):
        p.track(bad)
    with pytest.raises(ValueError, match="qd_ref must have the shape of q_ref"):
        p.track(np.tile(q, (4, 1)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="qdd_ref must contain only finite values"):
        p.track(q, None, np.full(6, np.nan))
    assert p.sim_time == 0.0  # nothing moved


def test_the_puma_preset_takes_the_arms_keywords_but_not_robot_or_armature():
    import inspect

    from vqtam.robot import DynamicArm

    arm = set(inspect.signature(DynamicArm).parameters) - {"robot", "armature"}
    assert set(inspect.signature(DynamicPuma).parameters) == arm
    for bad in ({"robot": "UR5"}, {"armature": 0.1}):
        with pytest.raises(TypeError, match=next(iter(bad))):
            DynamicPuma(**bad)
    a = DynamicPuma(payload_kg=1.0, settle_time=0.05)
    b = DynamicArm("Puma560", payload_kg=1.0, settle_time=0.05)
    q0 = a.read().q
    a.command(q0 + 0.05)
    b.command(q0 + 0.05)
    np.testing.assert_array_equal(a.read().q, b.read().q)  # the preset is the arm, bit for bit


@pytest.mark.parametrize("cap", [None, 0.2])
def test_the_planned_peak_speed_is_the_commanded_references_peak(cap):
    from vqtam.robot.plants.quintic_move import move_ticks

    arm = DynamicPuma(settle_time=0.2)
    arm.limit_speed(None if cap is None else np.full(6, cap))
    q0 = arm.read().q
    q1 = q0 + np.array([0.3, -0.2, 0.1, 0.0, 0.05, -0.4])
    n, n_move = move_ticks(arm, q0, q1)
    qr, qdr, _ = quintic_reference(q0, q1, n, n_move, arm.dt)
    assert qr.shape == (n, 6) and np.array_equal(qr[-1], q1) and not qdr[n_move:].any()
    planned = arm.planned_peak_speed(q0, q1)
    np.testing.assert_allclose(np.abs(qdr).max(axis=0), planned, rtol=2e-3)
    if cap is not None:  # stretched to 90 % of the cap, the hold kept
        assert planned.max() <= 0.9 * cap + 1e-12 and n - n_move == 60
