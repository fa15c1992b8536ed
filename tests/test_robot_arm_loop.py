"""Any arm in the closed loop: a Panda and a UR5 reproduce an eight placed in their workspace.

Memory 2, the paper's settings, closed loop through the existing ``reproduce``, on the
kinematic and the dynamic plants, through the API and the CLI; a generated case (another
arm, another placement and shape per seed).
"""

import numpy as np
import pytest

import vqtam
from vqtam.cli import main
from vqtam.robot import (
    EIGHT_NAMES,
    DynamicArm,
    KinematicArm,
    Supervisor,
    ee_positions,
    place_eight,
    read_log,
    reproduce,
    resolve_arm,
    teach,
)
from vqtam.robot.plants.arms import joint_limits, nominal_pose

pytestmark = pytest.mark.kernels  # fit and reproduce run the compiled kernels


def nrmse_deg(desired, actual):
    return float(np.rad2deg(vqtam.nrmse(desired, actual)))


_LIMITS = {"Panda": "auto", "UR5": None}


def _plant(kind, robot, q0, seed=0):
    if kind == "kinematic":
        return KinematicArm(robot, tracking_std_deg=0.5, random_state=seed, q0=q0)
    # short settles keep the test fast; the UR5's model has no torque limits: none, explicitly
    return DynamicArm(robot, settle_time=0.3, q0=q0, torque_limits=_LIMITS[robot])


@pytest.mark.parametrize("robot", ["Panda", "UR5"])
@pytest.mark.parametrize("kind", ["kinematic", "dynamic"])
def test_memory_two_reproduces_a_placed_eight_within_one_degree(robot, kind):
    eight = place_eight(robot, "vertical_gerono")
    taught = teach(_plant(kind, robot, eight.joints[0]), eight.joints)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    plant = _plant(kind, robot, eight.joints[0], seed=10)
    if kind == "dynamic":
        plant = DynamicArm(robot, settle_time=0.3, payload_kg=1.0, q0=eight.joints[0],
                           torque_limits=_LIMITS[robot])  # fmt: skip
    log = reproduce(model, plant, model.start_histories_[0], 8, Supervisor())
    assert log.completed, log.stop_message
    assert log.measured.shape == (8, resolve_arm(robot).n)
    assert nrmse_deg(eight.desired(8), log.measured) < 1.0
    assert eight.reproduced(log.trajectory(include_start=True)) == eight.distinct_states
    assert log.meta["robot"] == robot
    # the log's tool path is the arm's own forward kinematics
    assert np.allclose(log.ee_positions, ee_positions(log.measured, resolve_arm(robot)))


def test_memory_one_fails_on_the_panda_as_on_the_puma():
    eight = place_eight("Panda", "vertical_gerono")
    taught = teach(KinematicArm("Panda", 0.5, random_state=0), eight.joints)
    model = vqtam.TrajectoryModel(memory=1, random_state=0).fit(taught, cyclic=True)
    sup = Supervisor(novelty_threshold=None, max_joint_step=None)
    log = reproduce(model, KinematicArm("Panda", 0.5, random_state=10), taught[:1], 16, sup)
    assert len(eight.reproduced(log.trajectory(include_start=True))) <= 3
    assert nrmse_deg(eight.desired(log.n_steps), log.measured) > 5.0


def _check_eight(eight, robot):
    model = resolve_arm(robot)
    lo, hi = joint_limits(model)
    q = eight.joints
    assert q.shape == (9, model.n) and np.array_equal(q[0], q[4]) and np.array_equal(q[0], q[8])
    assert np.abs(ee_positions(q, model) - eight.points).max() < 1e-6
    assert np.all(q >= lo + np.deg2rad(5) - 1e-12) and np.all(q <= hi - np.deg2rad(5) + 1e-12)
    assert not any(any(model.islimit(row)) for row in q)
    assert np.abs(np.diff(q, axis=0)).max() <= np.deg2rad(60)
    # the two successors of the crossing lie apart: memory 1 cannot tell the lobes apart
    assert np.linalg.norm(q[1] - q[5]) > np.deg2rad(10)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_generated_eight_on_another_arm(seed):
    rng = np.random.default_rng(seed)
    robot = ("UR10", "Panda", "UR3")[seed - 1]
    name = EIGHT_NAMES[rng.integers(len(EIGHT_NAMES))]
    model = resolve_arm(robot)
    centre = np.asarray(model.fkine(nominal_pose(model)).t) + rng.uniform(-0.04, 0.04, 3)
    scale = float(rng.uniform(0.4, 0.6))
    eight = place_eight(robot, name, centre=centre, scale=scale, seed=seed)
    assert eight.robot == robot and eight.scale == scale
    assert np.allclose(eight.points[0], centre)
    _check_eight(eight, robot)
    taught = teach(KinematicArm(robot, 0.5, random_state=seed), eight.joints)
    fitted = vqtam.TrajectoryModel(memory=2, random_state=seed).fit(taught, cyclic=True)
    plant = KinematicArm(robot, 0.5, random_state=seed + 10)
    log = reproduce(fitted, plant, fitted.start_histories_[0], 8, Supervisor())
    assert log.completed, log.stop_message
    assert nrmse_deg(eight.desired(8), log.measured) < 1.0


@pytest.mark.parametrize("robot", ["Panda", "UR5"])
@pytest.mark.parametrize("name", EIGHT_NAMES)
def test_every_eight_fits_the_panda_and_the_ur5(robot, name):
    eight = place_eight(robot, name)
    assert eight.scale == 1.0 and eight.config == "ikine_LM"
    _check_eight(eight, robot)


def test_the_cli_teaches_fits_reproduces_and_plots_on_any_arm(tmp_path, capsys):
    for robot, plant in (("Panda", "dynamic"), ("UR5", "kinematic")):
        taught, model, run = (tmp_path / f"{robot}_{n}" for n in ("t.csv", "m.npz", "r.csv"))
        common = ["--robot", robot, "--plant", plant]
        common += ["--settle-time", "0.3"] if plant == "dynamic" else []  # kinematic: refused
        assert main(["teach", "--eight", "saddle_3d", "-o", str(taught), *common]) == 0
        assert f"on the {plant} {robot}" in capsys.readouterr().out
        assert main(["fit", str(taught), "--cyclic", "-o", str(model)]) == 0
        argv = ["reproduce", str(model), "--eight", "saddle_3d", "--steps", "8", "-o", str(run)]
        assert main([*argv, *common]) == 0
        out = capsys.readouterr().out
        assert f"8 of 8 steps on the {plant} {robot}; stop: completed" in out
        log = read_log(run)
        assert log.meta["robot"] == robot and log.measured.shape[1] == resolve_arm(robot).n
        eight = place_eight(robot, "saddle_3d")
        assert nrmse_deg(eight.desired(8), log.measured) < 1.0
        png = tmp_path / f"{robot}.png"
        assert main(["plot", str(run), "-o", str(png)]) == 0  # the arm from the log
        assert png.stat().st_size > 1000


def test_a_floor_under_the_pandas_hand_stops_the_run_with_collision():
    eight = place_eight("Panda", "vertical_gerono")
    taught = teach(KinematicArm("Panda", 0.0), eight.joints)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    low = eight.points[:, 2].min()  # the hand's lowest point on the eight
    for gap, reason in ((0.06, "completed"), (0.03, "collision")):  # clearance 0.05 m
        # the skeleton (from the shoulder): the Panda's meshes reach down to its base, so
        # the mesh model finds this floor inside link 1 at the start (below)
        sup = Supervisor(obstacles=[f"floor:z={low - gap:.4f}"], geometry="skeleton")
        log = reproduce(model, KinematicArm("Panda", 0.0), taught[:2], 8, sup)
        assert log.stop_reason == reason, log.stop_message
    assert "tool at" in log.stop_message
    sup = Supervisor(obstacles=[f"floor:z={low - 0.06:.4f}"])
    log = reproduce(model, KinematicArm("Panda", 0.0), taught[:2], 8, sup)
    assert log.stop_reason == "collision" and "link 1 at" in log.stop_message


def test_a_working_pose_places_the_eight_where_the_named_pose_cannot():
    from vqtam.robot import UnreachableError

    # the KR5's named poses are stretched out: no scale fits; a bent working pose does
    with pytest.raises(UnreachableError, match=r"does not fit the workspace of the KR5.*state"):
        place_eight("KR5", "vertical_gerono")
    q0 = np.deg2rad([30.0, -90.0, 60.0, 270.0, -75.0, 90.0])
    eight = place_eight("KR5", "vertical_gerono", q0=q0)
    assert eight.scale == 1.0 and np.allclose(eight.points[0], resolve_arm("KR5").fkine(q0).t)
    _check_eight(eight, "KR5")
    with pytest.raises(ValueError, match=r"q0 must have shape \(6,\)"):
        place_eight("KR5", "vertical_gerono", q0=np.zeros(7))
