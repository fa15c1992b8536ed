"""Prismatic joints in metres everywhere, shown in mm (issue 16, item 4): the Stanford arm's
joint 3 was handled as degrees (noise, margins, step checks, summaries, log columns, plots)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import vqtam
from vqtam.cli import main
from vqtam.io import write_trajectory
from vqtam.robot import KinematicArm, Supervisor, read_log, reproduce, teach
from vqtam.robot.plants.joint_units import (
    format_joint,
    from_display,
    per_joint,
    per_kind,
    prismatic_joints,
    to_display,
    unit_labels,
)

PRISMATIC = np.array([False, False, True, False, False, False])  # the Stanford arm


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 8).flatmap(lambda n: st.tuples(
    arrays(float, (3, n), elements=st.floats(-1e3, 1e3)), arrays(bool, n))))  # fmt: skip
def test_the_unit_conversion_roundtrips_and_scales_by_kind(case):
    values, pris = case
    shown = to_display(values, pris)
    assert np.allclose(from_display(shown, pris), values, rtol=1e-12, atol=1e-12)
    assert np.allclose(shown[:, pris], 1000.0 * values[:, pris])  # m -> mm
    assert np.allclose(shown[:, ~pris], np.rad2deg(values[:, ~pris]))  # rad -> deg
    kinds = per_kind(values, pris)
    assert set(kinds) == {u for u in unit_labels(pris)}  # never deg and mm in one number
    if pris.any():
        assert np.allclose(kinds["mm"], shown[:, pris])


def test_one_threshold_is_x_deg_on_revolute_and_x_mm_on_prismatic_joints():
    assert np.allclose(per_joint(np.deg2rad(2.0), PRISMATIC), [np.deg2rad(2)] * 2 + [0.002] + [
        np.deg2rad(2)] * 3)  # fmt: skip
    assert np.array_equal(per_joint([1, 2, 3, 4, 5, 6], PRISMATIC), [1, 2, 3, 4, 5, 6])
    assert format_joint(0.3048, True) == "304.80 mm" and format_joint(np.pi, False) == "180.00 deg"


def test_the_stanford_models_joint_3_is_prismatic_on_every_plant():
    plant = KinematicArm("Stanford", random_state=0)
    assert np.array_equal(plant.prismatic, PRISMATIC)
    assert np.array_equal(prismatic_joints(plant.robot), PRISMATIC)
    assert not KinematicArm("Puma560").prismatic.any()


def _cycle(plant, n=12):
    """A joint-space figure-eight around the arm's pose: joint 3 moves +-40 mm."""
    t = np.linspace(0.0, 2 * np.pi, n + 1)[:-1, None]
    amp = np.array([0.3, 0.2, 0.04, 0.25, 0.15, 0.1])
    phase = np.hstack([np.sin(t), np.sin(2 * t), np.sin(t), np.cos(t), np.sin(2 * t), np.sin(t)])
    return plant.read().q + amp * phase


def test_a_kinematic_stanford_arm_is_reproduced_with_joint_3_in_metres(tmp_path):
    via = _cycle(KinematicArm("Stanford"))
    taught = teach(KinematicArm("Stanford", 0.5, random_state=1, q0=via[0]), via)
    dev = np.abs(taught - via)
    assert dev[:, 2].max() < 0.003  # 0.5 mm noise on the slider (it was 0.5 deg = 8.7 mm)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    plant = KinematicArm("Stanford", 0.5, random_state=2, q0=via[0])
    path = tmp_path / "run.csv"
    log = reproduce(model, plant, model.start_histories_[0], 12, Supervisor(), path)
    assert log.completed, log.stop_message
    assert "deg (revolute)," in log.stop_message and "mm (prismatic)" in log.stop_message
    assert log.meta["joint_units"] == ["rad", "rad", "m", "rad", "rad", "rad"]
    header = next(ln for ln in path.read_text().splitlines() if not ln.startswith("#"))
    assert "setpoint3_m" in header and "measured3_m" in header and "setpoint2_rad" in header
    again = read_log(path)
    assert np.array_equal(again.measured, log.measured)
    err = per_kind(log.measured - np.roll(via, -1, axis=0)[:12], PRISMATIC)  # from state 1
    assert np.sqrt(np.mean(err["mm"] ** 2)) < 3.0 and np.sqrt(np.mean(err["deg"] ** 2)) < 2.0


def _reset(sup, plant):
    sup.reset(plant, object(), plant.read().q, None)
    return sup


def test_supervisor_thresholds_apply_per_joint_type():
    plant = KinematicArm("Stanford", 0.0)
    sup = _reset(Supervisor(limit_margin=np.deg2rad(2.0), max_joint_step=np.deg2rad(5.0)), plant)
    assert sup.limit_margin_[2] == pytest.approx(0.002) and sup.max_joint_step_[2] == 0.005
    lo = plant.qlim[0, 2]
    q = plant.read().q.copy()
    q[2] = lo + 0.003  # 3 mm inside: fine with a 2 mm margin (it was 2 deg = 34.9 mm)
    sup._last_setpoint = q.copy()
    assert sup.check_setpoint(q) is None
    q[2] = lo + 0.001
    stop = sup.check_setpoint(q)
    assert stop.reason == "joint_limit"
    assert "joint 3 = 305.80 mm is within 2.00 mm of (or beyond) its lower limit 304.80 mm" in (
        stop.message
    )
    sup._last_setpoint = q.copy()
    q2 = q.copy()
    q2[2] += 0.006  # 6 mm in one step, above 5 mm
    stop = sup.check_setpoint(q2)
    assert stop.reason == "velocity" and "moves 6.00 mm in one step" in stop.message


def test_a_start_beyond_the_slider_is_named_in_mm():
    plant = KinematicArm("Stanford", 0.0)
    q = plant.read().q.copy()
    q[2] = 1.3
    with pytest.raises(ValueError, match=r"joint 3 = 1300.00 mm is outside its limits \[304.8 mm"):
        plant.command(q)


def test_the_cli_gives_per_joint_speed_lists_in_deg_s_and_mm_s():
    from vqtam.cli.supervisor_options import supervisor_from_args

    class Args:
        max_step_deg, max_speed_deg = "off", [90.0, 90.0, 200.0, 90.0, 90.0, 90.0]
        timeout, no_timestamp_check, limit_margin_deg, link_radius = "off", False, 2.0, 0.05
        no_novelty, novelty_margin_deg, no_swept, sweep_spacing_mm = True, 5.0, False, None
        frozen_readings, frozen_motion_deg, max_tracking_error_deg = "off", 0.5, "off"
        echo_readings, command_timeout = "off", "off"

    sup = supervisor_from_args(Args(), [], 6, PRISMATIC)
    assert sup.max_joint_speed[2] == pytest.approx(0.2)  # 200 mm/s
    assert sup.max_joint_speed[0] == pytest.approx(np.deg2rad(90.0))
    sup = supervisor_from_args(Args(), [], 6, None)  # no arm known: all revolute
    assert sup.max_joint_speed[2] == pytest.approx(np.deg2rad(200.0))


def test_the_cli_teaches_reproduces_and_plots_the_stanford_in_mm(tmp_path, capsys):
    via_csv, taught, model, run = (tmp_path / n for n in ("v.csv", "t.csv", "m.npz", "r.csv"))
    write_trajectory(via_csv, _cycle(KinematicArm("Stanford")))
    common = ["--robot", "Stanford"]
    assert main(["teach", "--csv", str(via_csv), "-o", str(taught), *common]) == 0
    out = capsys.readouterr().out
    assert "deg (revolute)," in out and "mm (prismatic)" in out
    assert main(["fit", str(taught), "--cyclic", "-o", str(model)]) == 0
    assert main(["reproduce", str(model), "--steps", "8", "-o", str(run), *common]) == 0
    assert "stop: completed" in capsys.readouterr().out
    log = read_log(run)
    assert log.meta["joint_units"][2] == "m"
    assert main(["plot", str(run), "-o", str(tmp_path / "r.png")]) == 0
    from vqtam.robot.figures.states import plot_log

    fig = plot_log(log)
    ax_deg, ax_mm = fig.axes[1], fig.axes[2]
    assert (
        ax_deg.get_ylabel() == "joint angle (deg)" and ax_mm.get_ylabel() == "prismatic joint (mm)"
    )
    (line,) = [ln for ln in ax_mm.get_lines() if ln.get_label() == "joint 3 (mm)"]
    assert 300 < np.min(line.get_ydata()) and np.max(line.get_ydata()) < 1270  # mm, not deg


def test_a_mujoco_slide_joints_following_error_is_judged_in_mm(tmp_path):
    pytest.importorskip("mujoco")
    from vqtam.robot.plants.mujoco import ProtectiveStop, plant_from_file

    xml = tmp_path / "slider.xml"
    xml.write_text(
        """<mujoco model="slider"><option gravity="0 0 0"/><worldbody><body name="a">
        <joint name="turn" type="hinge" axis="0 0 1" range="-1 1"/>
        <geom type="box" size="0.1 0.05 0.05" mass="2"/><body name="b">
        <joint name="slide" type="slide" axis="1 0 0" range="0 0.3"/>
        <geom type="box" size="0.05 0.05 0.05" mass="1"/></body></body></worldbody>
        <actuator><motor joint="turn" forcelimited="true" forcerange="-20 20"/>
        <motor joint="slide" forcelimited="true" forcerange="-50 50"/></actuator></mujoco>"""
    )
    plant = plant_from_file(xml, q0=np.array([0.0, 0.1]), max_following_error_deg=1.5)
    assert np.array_equal(plant.prismatic, [False, True])
    assert np.array_equal(plant.torque_limits, [20.0, 50.0])  # the MJCF's forcerange
    target = plant.data.qpos.copy()
    target[1] += 0.002  # 2 mm: beyond 1.5 mm (as 1.5 deg it was 26 mm and passed)
    with pytest.raises(
        ProtectiveStop, match=r"joint 2 is 2.00 mm from its setpoint.*limit 1.5 mm"
    ):
        plant._check_following(target, 1, plant.saturated_steps, "the test")


def test_ik_paths_step_bound_is_mm_on_the_slider():
    from vqtam.robot.paths.ik import UnreachableError, ik_path
    from vqtam.robot.plants.arms import resolve_arm

    model = resolve_arm("Stanford")
    q0 = np.array([0.2, 0.8, 0.6, 0.3, 0.5, 0.1])
    q1 = q0 + np.array([0, 0, 0.1, 0, 0, 0])  # the slider 100 mm out, nothing else
    T = model.fkine(q1)
    # 60 deg of step is 60 mm on the slider (it was 1.05 m: any slider move passed)
    with pytest.raises(UnreachableError, match=r"joint 3 would move 100.0 mm .*at most 60 mm"):
        ik_path("Stanford", [T.t], [T.R], q0=q0)
    q = ik_path("Stanford", [T.t], [T.R], q0=q0, max_step=np.deg2rad(120.0))
    assert np.allclose(q[0], q1, atol=1e-5)


def _novel_model(qe=0.01):
    from types import SimpleNamespace

    return SimpleNamespace(estimator_=SimpleNamespace(quantization_error_=qe), novelty=len)


def test_the_novelty_rule_never_sums_radians_and_metres_on_the_stanford():
    plant = KinematicArm("Stanford", 0.0)
    q = plant.read().q
    # one distance over the delay vector would add joint 3's metres to the others' radians:
    # a single number is refused, naming the pair to pass (the pair: tests/test_robot_novelty_kinds)
    with pytest.raises(ValueError, match=r"a pair \(revolute rad, prismatic m\).*joint\(s\) 3"):
        Supervisor(novelty_threshold=0.5).reset(plant, _novel_model(), q, None)
    sup = Supervisor()  # "auto" on a model with no delay vector to split: off, and why
    sup.reset(plant, _novel_model(), q, None)
    assert sup.novelty_threshold_ is None and not sup.needs_novelty
    assert sup.info()["novelty_rule"].startswith("off: prismatic joint(s) 3 (m)")
    puma = KinematicArm("Puma560", 0.0)
    sup.reset(puma, _novel_model(), puma.read().q, None)  # a revolute arm keeps the rule
    assert sup.novelty_threshold_ == pytest.approx(0.03 + np.deg2rad(5.0))
    assert "novelty_rule" not in sup.info()


def test_a_reproduction_on_the_stanford_logs_both_novelty_thresholds(tmp_path):
    via = _cycle(KinematicArm("Stanford"))
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(via, cyclic=True)
    plant = KinematicArm("Stanford", 0.0, q0=via[0])
    log = reproduce(model, plant, model.start_histories_[0], 4, Supervisor(), tmp_path / "r.csv")
    assert log.completed, log.stop_message
    got = log.meta["novelty_threshold"]  # the rule is on, one threshold per joint kind
    assert set(got) == {"revolute_rad", "prismatic_m"} and "novelty_rule" not in log.meta
    assert read_log(tmp_path / "r.csv").meta["novelty_threshold"] == got


def test_an_all_prismatic_arms_novelty_margin_is_millimetres():
    from vqtam.robot.safety.thresholds import novelty_unit, resolve_novelty

    margin = np.deg2rad(5.0)  # "5 deg" of margin: 5 mm on a slider (it was 87 mm)
    got = resolve_novelty("auto", _novel_model(0.002), 3.0, margin, [True, True])
    assert got == pytest.approx(0.006 + 0.005)
    assert resolve_novelty("auto", _novel_model(0.002), 3.0, margin, [False, False]) == (
        pytest.approx(0.006 + margin)
    )
    assert [novelty_unit(p) for p in ([False], [True, True], [True, False])] == [
        "rad",
        "m",
        "mixed",
    ]


def _stanford_eight(name):
    from vqtam.robot.paths.eights import Eight

    joints = np.vstack(
        [_cycle(KinematicArm("Stanford"), 8), _cycle(KinematicArm("Stanford"), 8)[:1]]
    )
    return Eight(name, "a test eight", joints, np.zeros((9, 3)), np.eye(3), robot="Stanford")


def test_teach_list_gives_the_sliders_span_in_mm(monkeypatch, capsys):
    import vqtam.robot
    import vqtam.robot.paths.placement as placement

    for where in (vqtam.robot, placement):  # wherever the command looks the eight up
        monkeypatch.setattr(where, "eight_for", lambda robot, name: _stanford_eight(name))
    assert main(["teach", "--list", "--robot", "Stanford"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4
    # joint 3 moves +-40 mm: 80 mm (as degrees it read "5", 0.08 rad)
    assert all("joint spans 34 deg, 23 deg, 80 mm, 29 deg," in ln for ln in lines), lines
    assert repr(_stanford_eight("x")).endswith("80 mm, 29 deg, 17 deg, 11 deg)")


def test_teach_list_names_an_eight_that_does_not_fit_instead_of_failing(capsys):
    assert main(["teach", "--list", "--robot", "Stanford"]) == 0  # it stopped at the first
    out = capsys.readouterr().out
    for name in vqtam.robot.EIGHT_NAMES:
        assert name in out
    assert "does not fit this arm" in out


def test_a_novelty_stop_on_an_all_prismatic_arm_is_in_mm():
    from types import SimpleNamespace

    gantry = SimpleNamespace(  # two sliders, nothing else: a driver with no robot model
        n_joints=2, qlim=np.array([[0.0, 0.0], [0.5, 0.5]]), prismatic=[True, True], robot=None
    )
    sup = Supervisor(max_joint_speed=None)
    sup.reset(gantry, _novel_model(0.002), np.array([0.2, 0.2]), None)
    assert sup.novelty_threshold_ == pytest.approx(0.006 + 0.005)
    stop = sup.check_setpoint(np.array([0.2, 0.2]), novelty=0.02)
    assert stop.reason == "novelty"
    assert "20.00 mm from its winner, above the novelty threshold 11.00 mm" in stop.message
