"""The MuJoCo PUMA 560: one arm with the toolbox's, its servo, per-step collisions, files."""

import functools
import os

import numpy as np
import pytest

if "DISPLAY" not in os.environ:  # as vqtam.robot.plants.mujoco does, before mujoco's first import
    os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

import vqtam  # noqa: E402
from vqtam.robot import KinematicPuma, Supervisor, figure_eights, reproduce, teach  # noqa: E402
from vqtam.robot.plants.kinematics import new_puma560  # noqa: E402
from vqtam.robot.plants.mujoco.model import (  # noqa: E402
    FLANGE_OFFSET,
    PUMA_TORQUE_LIMITS,
    load_model_file,
    puma560_model,
    puma560_spec,
)
from vqtam.robot.plants.mujoco.plant import ProtectiveStop  # noqa: E402
from vqtam.robot.plants.mujoco.puma import MujocoPuma, plant_from_file  # noqa: E402

EIGHTS = figure_eights()
DEG = np.pi / 180


@functools.cache
def taught_model(eight, memory):
    taught = teach(KinematicPuma(0.5, random_state=0), eight.joints)
    return vqtam.TrajectoryModel(memory=memory, random_state=0).fit(taught, cyclic=True)


def _inverse(model, q, qd, qdd):
    """mj_inverse without constraints (joint limits would add their own forces)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, d)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, d, M)
    return d.qfrc_inverse.copy(), M


# ---------------------------------------------------------------------------- one arm
# Tolerance 1e-9 N m (and kg m^2): both sides are exact recursive algorithms on the same
# parameters in double precision, so they differ only by rounding (the inertias' rotation into
# the body frames and back through an eigendecomposition): measured below 1e-13. A wrong
# centre of mass, frame or armature shows as 1e-3 or more.
TOL = 1e-9


@pytest.mark.parametrize(
    ("params", "toolbox"),
    [
        ({}, {}),
        ({"mass_error_pct": 20.0, "inertia_error_pct": -10.0}, {"fm": 1.2, "fi": 0.9}),
        ({"friction": True}, {"viscous": True}),
    ],
    ids=["nominal", "mass-inertia-error", "viscous-friction"],
)
def test_inverse_dynamics_agree_with_the_toolbox_at_random_states(params, toolbox):
    model = puma560_model(geometry=False, **params)
    robot = new_puma560()
    for link in robot.links:
        link.m = link.m * toolbox.get("fm", 1.0)
        link.I = np.asarray(link.I) * toolbox.get("fi", 1.0)
    robot = robot.nofriction(coulomb=True, viscous=not toolbox.get("viscous", False))
    robot.delete_rne()
    rng = np.random.default_rng(3)
    lo, hi = robot.qlim
    for _ in range(10):
        q = rng.uniform(lo, hi)
        qd, qdd = rng.uniform(-2, 2, (2, 6))
        tau, M = _inverse(model, q, qd, qdd)
        np.testing.assert_allclose(tau, robot.rne(q, qd, qdd), rtol=0, atol=TOL)
        np.testing.assert_allclose(M, robot.inertia(q), rtol=0, atol=TOL)
        g, _ = _inverse(model, q, np.zeros(6), np.zeros(6))
        np.testing.assert_allclose(g, robot.gravload(q), rtol=0, atol=TOL)
        assert np.abs(robot.gravload(q)).max() > 1.0  # the comparison is not of zeros


def test_a_wrong_parameter_would_show():
    # the oracle can fail: a 1 % mass error is far outside the tolerance
    model = puma560_model(geometry=False, mass_error_pct=1.0)
    q = np.array(new_puma560().qn)
    g, _ = _inverse(model, q, np.zeros(6), np.zeros(6))
    assert np.abs(g - new_puma560().gravload(q)).max() > 1e-3


def test_body_frames_are_the_toolbox_frames():
    model = puma560_model()
    d = mujoco.MjData(model)
    robot = new_puma560()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(*robot.qlim)
        d.qpos[:] = q
        mujoco.mj_kinematics(model, d)
        T = robot.fkine_all(q)
        for i in range(1, 7):  # body i sits in DH frame i - 1
            np.testing.assert_allclose(d.xpos[i], T[i - 1].t, atol=1e-12)
            np.testing.assert_allclose(d.xmat[i].reshape(3, 3)[:, 2], T[i - 1].R[:, 2], atol=1e-12)


def test_payload_is_a_body_at_the_flange():
    # its gravity torque is J_p(q)^T m g at the flange point, by the toolbox's Jacobian
    from spatialmath import SE3

    kg = 3.0
    with_payload = puma560_model(geometry=False, payload_kg=kg)
    bare = puma560_model(geometry=False)
    robot = new_puma560()
    robot.tool = SE3.Tz(FLANGE_OFFSET)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(*robot.qlim)
        z = np.zeros(6)
        dg = _inverse(with_payload, q, z, z)[0] - _inverse(bare, q, z, z)[0]
        J = robot.jacob0(q)[:3]
        np.testing.assert_allclose(dg, J.T @ np.array([0, 0, kg * 9.81]), atol=1e-9)


def test_torque_limits_are_the_published_ones():
    model = puma560_model(geometry=False)
    np.testing.assert_allclose(model.actuator_ctrlrange[:, 1], PUMA_TORQUE_LIMITS)
    half = MujocoPuma(torque_scale=0.5)
    np.testing.assert_allclose(
        half.model.actuator_ctrlrange[:, 1], 0.5 * np.array(PUMA_TORQUE_LIMITS)
    )


# ---------------------------------------------------------------------------- the plant
def test_reaches_a_setpoint_and_the_encoders_quantise():
    p = MujocoPuma(encoder_noise_counts=0.0)
    q0 = p.read().q
    sp = q0 + np.deg2rad([20, -15, 20, 25, -20, 30])
    p.command(sp)
    m = p.read()
    assert np.abs(m.q - sp).max() < 0.05 * DEG
    assert m.timestamp == pytest.approx(1.0)
    counts = m.q * p._cpr
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)  # whole counts
    assert np.all(1 / p._cpr < 0.01 * DEG)  # about 0.005 deg per count


def test_unknown_payload_adds_tracking_error_the_controller_does_not_cancel():
    sp = np.array(new_puma560().qn) + np.deg2rad([20, -15, 20, 25, -20, 30])
    errs = []
    for kg in (0.0, 2.5, 5.0):
        p = MujocoPuma(payload_kg=kg, encoder_noise_counts=0.0)
        p.command(sp)
        errs.append(np.abs(p.read().q - sp).max())
    assert errs[0] < errs[1] < errs[2]
    assert errs[2] < 1.5 * DEG  # inside the following-error limit


@pytest.mark.parametrize("eight", EIGHTS[:2], ids=[e.name for e in EIGHTS[:2]])
def test_ten_kg_payload_trips_the_drive_never_a_silent_completed(eight):
    # largest joint error over the eight (measured, no trip): 10 kg 2.03 deg, 5 kg 1.03 deg;
    # the default limit 1.5 deg sits half-way
    model = taught_model(eight, 2)
    log = reproduce(
        model, MujocoPuma(payload_kg=10.0, q0=eight.joints[0]), model.start_histories_[0], 8
    )
    assert log.stop_reason == "following_error", log.stop_message
    assert "deg from its setpoint" in log.stop_message
    ok = reproduce(
        model, MujocoPuma(payload_kg=5.0, q0=eight.joints[0]), model.start_histories_[0], 8
    )
    assert ok.completed, ok.stop_message  # the boundary: 5 kg is carried


def test_saturation_is_counted_and_reported():
    # 5 % of the published torques cannot hold the arm; 0.3 s, before the sagging arm meets
    # its own pedestal (a self-collision stop, as MuJoCo's self pairs see it after 0.9 s)
    p = MujocoPuma(torque_scale=0.05, settle_time=0.3)
    sp = p.read().q + np.deg2rad([20, -15, 20, 25, -20, 30])
    with pytest.raises(ProtectiveStop, match="torque limit in [1-9]") as err:
        p.command(sp)
    assert err.value.stop_reason == "following_error"
    assert p.saturated_steps > 0


# ---------------------------------------------------------------------------- Fig. 3 on MuJoCo
@pytest.mark.kernels
@pytest.mark.parametrize("eight", EIGHTS, ids=[e.name for e in EIGHTS])
def test_memory_two_reproduces_the_eight_within_one_degree_of_the_kinematic_run(eight):
    model = taught_model(eight, 2)
    start = model.start_histories_[0]
    kin = reproduce(model, KinematicPuma(0.0, q0=eight.joints[0]), start, 8, Supervisor())
    log = reproduce(model, MujocoPuma(q0=eight.joints[0]), start, 8, Supervisor())
    assert log.completed, log.stop_message
    assert np.rad2deg(np.abs(log.measured - kin.measured).max()) < 1.0  # measured: 0.012
    assert eight.reproduced(log.trajectory(include_start=True)) == eight.distinct_states


@pytest.mark.kernels
@pytest.mark.parametrize("eight", EIGHTS, ids=[e.name for e in EIGHTS])
def test_memory_one_fails_on_mujoco_as_on_the_other_plants(eight):
    model = taught_model(eight, 1)
    sup = Supervisor(novelty_threshold=None, max_joint_step=None)
    log = reproduce(model, MujocoPuma(q0=eight.joints[0]), model.start_histories_[0], 8, sup)
    path = log.trajectory(include_start=True)
    assert len(eight.reproduced(path)) <= 3
    assert set(eight.reproduced(path)) <= {0, 3, 7}
    assert not {1, 5} & set(eight.visited(path))


# ---------------------------------------------------------------------------- collisions
def _sphere_between_setpoints(eight, k, radius):
    """A sphere on the gripper tip's swept path halfway between states k and k + 1 (the wrist
    centre's path runs inside the wrist's collision capsules at the crossing, state 4)."""
    from vqtam.robot.plants.arm_geometry import arm_geometry
    from vqtam.robot.plants.kinematics import puma560

    v = arm_geometry("Puma560").meshes[6].reshape(-1, 3)
    tip = v[np.argmax(v[:, 2])]
    T = puma560().fkine((eight.joints[k] + eight.joints[k + 1]) / 2).A
    mid = T[:3, :3] @ tip + T[:3, 3]
    return f"sphere:{mid[0]},{mid[1]},{mid[2]},{radius}"


def _within_clearance(plant, q):
    plant.reset(q)
    mujoco.mj_forward(plant.model, plant.data)
    return plant._contact()


def test_thin_sphere_between_setpoints_stops_the_run_before_contact():
    eight = EIGHTS[0]
    model = taught_model(eight, 2)
    k = 4  # the crossing to state 5: the arm at both states is clear of the 5 mm sphere
    obstacle = _sphere_between_setpoints(eight, k, 0.005)
    probe = MujocoPuma(obstacles=[obstacle], clearance=0.015)
    assert _within_clearance(probe, eight.joints[k]) is None
    assert _within_clearance(probe, eight.joints[k + 1]) is None
    assert _within_clearance(probe, (eight.joints[k] + eight.joints[k + 1]) / 2)[0] < 0  # path
    # the supervisor's point check (the same capsules) passes both setpoints too
    sup = Supervisor(obstacles=[obstacle], link_radius=0.015)
    sup.reset(KinematicPuma(), model, eight.joints[0], None)
    assert sup.collision(eight.joints[k]) is None and sup.collision(eight.joints[k + 1]) is None
    # the per-step check stops the move from state 4 to state 5, before contact
    plant = MujocoPuma(obstacles=[obstacle], clearance=0.015, q0=eight.joints[0])
    log = reproduce(model, plant, model.start_histories_[0], 8)
    assert log.stop_reason == "collision", log.stop_message
    assert log.n_steps == k  # steps 0-3 reached states 1-4; step 4 was stopped on the way
    assert "without touching" in log.stop_message
    assert 0.0 < plant.min_distance < plant.clearance  # the closest it came, braking included
    assert np.isfinite(log.held_setpoint).all()


def test_the_same_run_without_the_sphere_or_with_it_out_of_the_way_completes():
    eight = EIGHTS[0]
    model = taught_model(eight, 2)
    for obstacles in ([], ["sphere:3,3,3,0.01"]):
        plant = MujocoPuma(obstacles=obstacles, q0=eight.joints[0])
        log = reproduce(model, plant, model.start_histories_[0], 8)
        assert log.completed, log.stop_message


def test_a_floor_under_the_path_stops_the_arm_and_it_stays_stopped():
    # at qn the tool tip is about 0.4 m high: a floor at 0.3 m is clear of it; lowering the
    # arm (joint 2 by -30 deg) reaches it
    p = MujocoPuma(obstacles=["floor:z=0.3"], clearance=0.02)
    q = np.array(p.read().q)
    p.command(q)  # holding still at qn is clear
    with pytest.raises(ProtectiveStop) as err:
        p.command(q + np.deg2rad([0, -30, 0, 0, 0, 0]))
    assert err.value.stop_reason == "collision"
    assert "without touching" in str(err.value)
    with pytest.raises(ProtectiveStop):
        p.command(q)  # no motion after a protective stop
    p.reset(q)  # the operator clears it
    p.command(q)
    assert p.stopped is None


# ---------------------------------------------------------------------------- files
def test_any_mjcf_file_by_path(tmp_path):
    path = tmp_path / "puma.xml"
    path.write_text(puma560_spec().to_xml())
    plant = plant_from_file(path, torque_limits=PUMA_TORQUE_LIMITS, q0=np.array(new_puma560().qn))
    assert plant.n_joints == 6
    sp = plant.read().q + 0.1
    plant.command(sp)
    assert np.abs(plant.read().q - sp).max() < 0.1 * DEG


_URDF = """<robot name="two">
  <link name="base"/>
  <link name="arm">{inertial}
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>"""
_INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" '
    'iyz="0"/></inertial>'
)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<mujoco><worldbody><body></mujoco>", "cannot load model file"),
        (_URDF.format(inertial=_INERTIAL, mesh="missing.stl"), "missing.stl"),
        (_URDF.format(inertial="", mesh="missing.stl"), "cannot load model file"),
    ],
    ids=["malformed-mjcf", "missing-mesh", "no-inertials"],
)
def test_bad_model_files_are_one_line_errors(tmp_path, text, match):
    suffix = ".xml" if text.startswith("<mujoco") else ".urdf"
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        load_model_file(path)
    assert "\n" not in str(err.value)
    with pytest.raises(FileNotFoundError):
        load_model_file(tmp_path / "none.xml")
    with pytest.raises(ValueError, match="URDF"):
        load_model_file(tmp_path / "model.txt")


# ---------------------------------------------------------------------------- CLI
@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from vqtam.cli import main

    d = tmp_path_factory.mktemp("cli")
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(d / "eight.csv")]) == 0
    assert main(["fit", str(d / "eight.csv"), "--cyclic", "-o", str(d / "model.npz")]) == 0
    return d / "model.npz"


def test_cli_reproduces_on_mujoco_and_stops_on_a_sphere(tmp_path, capsys, model_file):
    from vqtam.cli import main

    code = main(
        [
            "reproduce",
            str(model_file),
            "--plant",
            "mujoco",
            "--eight",
            "vertical_gerono",
            "--steps",
            "4",
            "-o",
            str(tmp_path / "run.csv"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "stop: completed" in out and "mujoco" in out
    eight = EIGHTS[0]
    code = main(
        [
            "reproduce",
            str(model_file),
            "--plant",
            "mujoco",
            "--steps",
            "8",
            "--link-radius",
            "0.015",
            "--obstacle",
            _sphere_between_setpoints(eight, 4, 0.005),
            "-o",
            str(tmp_path / "stop.csv"),
        ]
    )
    out = capsys.readouterr().out
    # the supervisor's swept check (on the skeleton) or the plant's per-step check (on the
    # meshes) stops it, whichever sees the sphere first; neither lets it complete
    assert code == 0 and "stop: collision" in out


@pytest.mark.parametrize(
    "text",
    ["<mujoco><worldbody><body></mujoco>", _URDF.format(inertial=_INERTIAL, mesh="gone.stl")],
    ids=["malformed", "missing-mesh"],
)
def test_cli_bad_robot_file_is_one_line_exit_2(tmp_path, capsys, model_file, text):
    from vqtam.cli import main

    path = tmp_path / ("arm.xml" if text.startswith("<mujoco") else "arm.urdf")
    path.write_text(text)
    code = main(
        [
            "reproduce",
            str(model_file),
            "--plant",
            "mujoco",
            "--robot-file",
            str(path),
            "-o",
            str(tmp_path / "run.csv"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "cannot load model file" in err and str(path) in err


def test_video_is_written_or_one_line_says_what_to_install(tmp_path, capsys, model_file):
    from vqtam.cli import main

    gif = tmp_path / "run.gif"
    code = main(
        [
            "reproduce",
            str(model_file),
            "--plant",
            "mujoco",
            "--steps",
            "1",
            "--settle-time",
            "0.2",
            "-o",
            str(tmp_path / "run.csv"),
            "--video",
            str(gif),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    if gif.exists():
        from PIL import Image

        with Image.open(gif) as im:
            assert im.n_frames >= 2 and im.size == (480, 360)
    else:
        line = [x for x in out.splitlines() if "no video" in x]
        assert len(line) == 1 and "apt-get install" in line[0]


def test_rendering_unavailable_is_one_line(monkeypatch):
    from vqtam.robot.plants.mujoco import render

    def broken(*a, **k):
        raise RuntimeError("no GL")

    monkeypatch.setattr(mujoco, "Renderer", broken)
    with pytest.raises(render.RenderUnavailable, match="apt-get install") as err:
        render.render_frames(puma560_model(), np.zeros((1, 6)))
    assert "\n" not in str(err.value)


# ---------------------------------------------------------------------------- the study
def test_study_robot_conditions_run_on_mujoco():
    from vqtam.study.experiments.paper import dynamic_unit
    from vqtam.study.settings import TORQUE_CONDITION, StudySettings

    base = StudySettings.tiny()
    s = base.with_plant("mujoco")
    assert s.plant == "mujoco" and TORQUE_CONDITION in s.robot_conditions
    assert (s.settle_time, s.move_fraction) == (1.0, 0.7)  # the torque limits need the time
    assert base.with_plant("dynamic") is base and s.with_plant("mujoco") is s
    out = dynamic_unit(s, 0, 0)
    names = [r["condition"] for r in out["E6_robot"]]
    assert names == [c.name for c in s.robot_conditions]
    nominal = out["E6_robot"][0]
    assert nominal["completed"] and nominal["n_steps"] == s.dynamic_steps
    assert nominal["nrmse_retrieval"] < 0.5 * DEG
    with pytest.raises(ValueError, match="plant"):
        base.with_plant("gazebo")


def test_study_cli_takes_the_plant(monkeypatch, tmp_path):
    import argparse

    from vqtam.cli import study

    args = argparse.Namespace(out=tmp_path, quick=True, seeds=None, plant="mujoco")
    assert study._command(args).endswith("--quick --plant mujoco")


def test_make_plant_mujoco_takes_the_puma_only():
    from vqtam.robot import make_plant

    assert isinstance(make_plant("mujoco", robot="Puma560"), MujocoPuma)
    with pytest.raises(ValueError, match="PUMA 560 only.*--robot-file"):
        make_plant("mujoco", robot="Panda")
