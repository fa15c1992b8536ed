"""The dense loop on the MuJoCo PUMA: ``MujocoPuma.track`` at 1 kHz through the one loop.

The eight is the toolbox's ``mstraj`` path (it passes its via points in motion, so two taps
tell the branches apart at the crossing), timed by ``min_segment_time`` within 80 % of the
PUMA's joint speed limits; the model is a memory-2 local linear VQTAM of via points 20 ms
apart, reproduced in ``via_points`` mode. The peer is the same loop on the ideal kinematic arm
(``KinematicPuma(0).track``: the reference exactly), and the toolbox's dynamic PUMA.
"""

import functools
import os

import numpy as np
import pytest

if "DISPLAY" not in os.environ:  # as vqtam.robot.plants.mujoco does, before mujoco's first import
    os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from vqtam import TrajectoryModel
from vqtam.robot import KinematicPuma, Supervisor, get_eight
from vqtam.robot.loop.dense import dense_eight, min_segment_time, reproduce_dense
from vqtam.robot.loop.dense_score import score_dense
from vqtam.robot.plants.kinematics import ee_positions, puma560
from vqtam.robot.plants.mujoco.puma import MujocoPuma
from vqtam.robot.safety.supervisor import PUMA560_JOINT_SPEED

DT = 1e-3
STRIDE = 20  # a via point every 20 ms
# measured (max over the run of |MuJoCo - kinematic| per tick): vertical 1.32 deg,
# horizontal 0.54, sagittal 0.54; the saddle needs more memory (kinematic NRMSE 2.7 deg)
TOL_DEG = 2.0
deg = np.rad2deg


@functools.cache
def case(name="vertical_gerono"):
    eight = get_eight(name)
    seg = min_segment_time(eight, 0.8 * PUMA560_JOINT_SPEED, method="mstraj")
    desired = dense_eight(eight, DT, seg, "mstraj", multiple_of=STRIDE)
    model = TrajectoryModel.paper(
        memory=2, random_state=0, n_neurons=200, sigma0=5.0, n_iter=5000, lag=1, output="llm"
    ).fit(desired[::STRIDE], cyclic=True)
    return eight, desired, model


def run(plant, model, desired, laps=2.0, supervisor=None, **kw):
    sup = Supervisor(max_joint_speed=None) if supervisor is None else supervisor
    return reproduce_dense(
        model,
        plant,
        model.start_histories_[0],
        round(laps * (len(desired) - 1)) * DT,
        "via_points",
        via_period=STRIDE * DT,
        supervisor=sup,
        move_to_start=False,
        **kw,
    )


def _check_follows_the_kinematic_run(name):
    eight, desired, model = case(name)
    kin = run(KinematicPuma(0.0, q0=desired[0]), model, desired)
    muj = run(MujocoPuma(q0=desired[0]), model, desired)
    assert kin.completed and muj.completed and muj.n_steps == kin.n_steps == 2 * (len(desired) - 1)
    assert np.allclose(np.diff(muj.timestamps), DT)  # one row per 1 ms physics step
    assert deg(np.abs(muj.measured - kin.measured).max()) < TOL_DEG
    score = score_dense(muj, desired, eight.cycle)
    assert score.states_in_order == 16  # both laps, every state, in the eight's order
    assert deg(score.nrmse) < 1.0


def test_memory_two_reproduces_the_dense_eight_on_mujoco_as_on_the_kinematic_arm():
    _check_follows_the_kinematic_run("vertical_gerono")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["horizontal_bernoulli", "sagittal_gerono"])
def test_memory_two_reproduces_the_other_dense_eights_on_mujoco(name):
    _check_follows_the_kinematic_run(name)


def test_track_is_the_servo_of_command_fed_one_sample_per_step():
    # a reference that is a command's own quintic, fed tick by tick, moves the arm as the
    # command does (same servo, same encoder noise stream)
    _, desired, _ = case()
    a, b = MujocoPuma(q0=desired[0]), MujocoPuma(q0=desired[0])
    a.command(desired[400])
    n = round(a.settle_time / a.dt)
    from vqtam.robot.plants.mujoco.plant import _quintic

    q, qd, qdd = _quintic(desired[0], desired[400], round(0.7 * n), a.dt)
    hold = np.repeat(desired[400][None, :], n - len(q), axis=0)
    zeros = np.zeros_like(hold)
    b.track(np.vstack([q, hold]), np.vstack([qd, zeros]), np.vstack([qdd, zeros]))
    assert np.array_equal(a.read().q, b.read().q) and a.sim_time == b.sim_time
    c = MujocoPuma(q0=desired[0])
    for k in range(len(q)):  # one sample per call, as the dense loop does
        c.track(q[k], qd[k], qdd[k])
    for k in range(len(hold)):
        c.track(hold[k])
    assert np.array_equal(c.read().q, b.read().q)


def test_track_refuses_a_bad_reference():
    plant = MujocoPuma()
    with pytest.raises(ValueError, match="q_ref must have shape"):
        plant.track(np.zeros(5))
    with pytest.raises(ValueError, match="q_ref row 1 joint 2"):
        plant.track([plant.read().q, plant.read().q + np.array([0, 10, 0, 0, 0, 0])])
    with pytest.raises(ValueError, match="qd_ref must have the shape"):
        plant.track(plant.read().q, np.zeros(3))


def test_track_trips_the_drive_on_a_reference_the_arm_cannot_follow():
    plant = MujocoPuma()
    q = plant.read().q
    from vqtam.robot.plants.mujoco.plant import ProtectiveStop

    with pytest.raises(ProtectiveStop, match="after 1 control tick") as info:
        plant.track(q + np.deg2rad([0, 5, 0, 0, 0, 0]))  # 5 deg in 1 ms
    assert info.value.stop_reason == "following_error"
    with pytest.raises(ProtectiveStop, match="protective stop"):
        plant.track(q)


# ---------------------------------------------------------------------------- rules
def test_the_speed_rule_fires_on_mujoco_in_the_dense_loop_at_its_boundary():
    # the free run's fastest reference sample, just above and just below the limit
    _, desired, model = case()
    free = run(MujocoPuma(q0=desired[0]), model, desired, laps=0.5)
    start = model.start_histories_[0][-1]
    ref = np.vstack([start, free.setpoints])
    speed = np.abs(np.diff(ref, axis=0)) / DT  # (ticks, 6) rad/s of the references sent
    peak = speed.max()
    first = int(np.flatnonzero(speed.max(axis=1) > 0.999 * peak)[0])
    over = run(
        MujocoPuma(q0=desired[0]),
        model,
        desired,
        laps=0.5,
        supervisor=Supervisor(max_joint_speed=0.999 * peak),
    )
    assert over.stop_reason == "speed" and over.n_steps == first
    assert "setpoint joint" in over.stop_message
    under = run(
        MujocoPuma(q0=desired[0]),
        model,
        desired,
        laps=0.5,
        supervisor=Supervisor(max_joint_speed=1.001 * peak),
    )
    assert under.completed and np.array_equal(under.setpoints, free.setpoints)


def _sphere_on_path(desired, k, radius):
    """A sphere centred on the tool's desired position at tick k, metres."""
    p = ee_positions(desired[k : k + 1], puma560())[0]
    return f"sphere:{p[0]:.4f},{p[1]:.4f},{p[2]:.4f},{radius}"


def test_the_supervisors_swept_collision_rule_fires_on_mujoco_in_the_dense_loop():
    _, desired, model = case()
    k = len(desired) // 3
    ball = _sphere_on_path(desired, k, 0.01)
    log = run(
        MujocoPuma(q0=desired[0]),  # the plant knows nothing of the sphere
        model,
        desired,
        laps=0.5,
        supervisor=Supervisor(max_joint_speed=None, obstacles=[ball], link_radius=0.03),
    )
    assert log.stop_reason == "collision" and "setpoint" in log.stop_message
    assert 0 < log.n_steps < k  # before the tool reaches the sphere's centre
    clear = run(MujocoPuma(q0=desired[0]), model, desired, laps=0.5)
    assert clear.completed


def test_the_plants_own_collision_check_stops_the_dense_loop_too():
    _, desired, model = case()
    k = len(desired) // 3
    ball = _sphere_on_path(desired, k, 0.01)
    plant = MujocoPuma(q0=desired[0], obstacles=[ball], clearance=0.03)
    log = run(plant, model, desired, laps=0.5)
    assert log.stop_reason == "collision" and "protective stop" in log.stop_message
    assert 0 < log.n_steps < k and plant.min_distance > 0.0  # stopped before contact


# ---------------------------------------------------------------------------- CLI
def test_cli_reproduces_densely_on_mujoco(tmp_path, capsys):
    from vqtam.cli import main
    from vqtam.io import save_model as save

    _, desired, model = case()
    save(model, tmp_path / "model.npz")
    out = tmp_path / "run.csv"
    code = main(
        [
            "reproduce",
            str(tmp_path / "model.npz"),
            "--plant",
            "mujoco",
            "--dense",
            "via_points",
            "--via-period",
            "0.02",
            "--duration",
            "1.0",
            "--max-speed-deg",
            "off",
            "-o",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0 and "1000 of 1000 control ticks" in text and "stop: completed" in text
    from vqtam.robot import read_log

    log = read_log(out)
    assert log.n_steps == 1000 and log.meta["mode"] == "via_points"
