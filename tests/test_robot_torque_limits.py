"""Torque limits of every dynamic plant (issue 16, item 2): the PUMA's as cited, other arms'
from their model or file, refused where missing or a placeholder, given or opted out of
explicitly (``torque_limits=``, ``--torque-limits``)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.cli import main
from vqtam.robot import DynamicArm, DynamicPuma, Supervisor, get_eight, reproduce, teach
from vqtam.robot.plants.torque_limits import (
    PANDA_TORQUE_LIMITS,
    TorqueLimitsMissing,
    model_torque_limits,
    placeholder_reason,
)

EIGHT = get_eight("vertical_gerono")


def test_an_arm_without_torque_limits_is_refused_in_one_line_that_says_how():
    with pytest.raises(TorqueLimitsMissing) as err:
        DynamicArm("UR5", settle_time=0.01)
    text = str(err.value)
    assert "'UR5' has no usable torque limits: none in the model" in text
    assert "torque_limits=[T1" in text and "--torque-limits" in text and "\n" not in text


def test_the_puma_keeps_its_cited_limits_and_takes_explicit_ones():
    from vqtam.robot.plants.mujoco.model import PUMA_TORQUE_LIMITS

    assert np.array_equal(DynamicPuma(settle_time=0.01).torque_limits, PUMA_TORQUE_LIMITS)
    weak = DynamicPuma(q0=EIGHT.joints[0], settle_time=0.5, torque_limits=[5.0] * 6)
    strong = DynamicPuma(q0=EIGHT.joints[0], settle_time=0.5)
    for plant in (weak, strong):
        plant.command(EIGHT.joints[1])
    assert np.array_equal(weak.torque_limits, [5.0] * 6)
    assert weak.saturated_steps > strong.saturated_steps  # the given limits are the ones used
    with pytest.raises(ValueError, match="torque_limits must be 6 positive torques"):
        DynamicPuma(torque_limits=[1, 2, 3, 4, 5, np.inf])


def test_explicit_limits_run_an_arm_whose_model_has_none():
    plant = DynamicArm("UR5", settle_time=0.05, torque_limits=[1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
    plant.command(plant.read().q + 0.2)
    assert plant.saturated_steps == plant.n_steps == 50  # 1 N m cannot hold the UR5 up


def test_none_opts_out_and_the_log_and_summary_say_so(tmp_path, capsys):
    plant = DynamicPuma(q0=EIGHT.joints[0], settle_time=0.05, torque_limits=None)
    assert plant.torque_limits is None
    taught = teach(DynamicPuma(q0=EIGHT.joints[0], settle_time=0.05), EIGHT.joints)
    import vqtam

    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    log = reproduce(model, plant, model.start_histories_[0], 3, Supervisor())
    assert "torque_limits" in log.meta and log.meta["torque_limits"] is None
    limited = DynamicPuma(q0=EIGHT.joints[0], settle_time=0.05)
    log = reproduce(model, limited, model.start_histories_[0], 3, Supervisor())
    assert log.meta["torque_limits"] == list(limited.torque_limits)


def test_the_dh_pandas_limits_are_its_urdf_twins_effort():
    from vqtam.robot.plants.arms import resolve_arm

    urdf, source = model_torque_limits(resolve_arm("urdf:Panda"), "urdf:Panda")
    assert source == "the URDF's effort" and np.array_equal(urdf, PANDA_TORQUE_LIMITS)
    assert np.array_equal(DynamicArm("Panda", settle_time=0.01).torque_limits, urdf)


def test_a_toolbox_urdf_with_effort_zero_is_a_placeholder():
    from vqtam.robot.plants.arms import resolve_arm

    lim, source = model_torque_limits(resolve_arm("urdf:LBR"), "LBR")
    assert source == "the URDF's effort" and np.all(lim == 0)
    assert placeholder_reason(lim) == "a value is 0, negative or not finite"


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.1, 1e4), min_size=2, max_size=7, unique=True),
    st.integers(0, 6),
    st.sampled_from([0.0, -1.0, np.inf, np.nan]),
)
def test_placeholders_are_told_from_real_limits(values, k, bad):
    assert placeholder_reason(values) is None  # distinct, positive, finite: real
    assert placeholder_reason([values[0]] * len(values)).startswith("every joint has the same")
    broken = list(values)
    broken[k % len(broken)] = bad
    assert placeholder_reason(broken) == "a value is 0, negative or not finite"


# ---------------------------------------------------------------------------- files
mujoco = pytest.importorskip("mujoco")

_LINK = """<link name="l{i}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>
  <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>"""
_JOINT = """<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>
  <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
  <limit lower="-1" upper="1" {effort} velocity="1"/></joint>"""


def _urdf(tmp_path, efforts) -> str:
    links = "".join(_LINK.format(i=i) for i in range(3))
    joints = "".join(
        _JOINT.format(i=i + 1, p=i, effort="" if e is None else f'effort="{e}"')
        for i, e in enumerate(efforts)
    )
    path = tmp_path / "two.urdf"
    path.write_text(f'<robot name="two">{links}{joints}</robot>')
    return path


def test_a_urdfs_effort_is_read_and_clamps_the_motors(tmp_path):
    from vqtam.robot.plants.mujoco import plant_from_file

    plant = plant_from_file(_urdf(tmp_path, [30, 10]))
    assert np.array_equal(plant.torque_limits, [30.0, 10.0])
    assert np.array_equal(plant.model.actuator_ctrlrange, [[-30, 30], [-10, 10]])
    given_ = plant_from_file(_urdf(tmp_path, [30, 10]), torque_limits=[5.0, 2.0])
    assert np.array_equal(given_.torque_limits, [5.0, 2.0])
    assert plant_from_file(_urdf(tmp_path, [30, 10]), torque_limits=None).torque_limits is None


@pytest.mark.parametrize(
    ("efforts", "why"),
    [([100, 100], "every joint has the same 100 N m"), ([30, None], "'j2' has no <limit effort")],
)
def test_a_urdf_without_real_effort_is_refused(tmp_path, efforts, why):
    from vqtam.robot.plants.mujoco import plant_from_file

    with pytest.raises(TorqueLimitsMissing, match=why) as err:
        plant_from_file(_urdf(tmp_path, efforts))
    assert "'two'" in str(err.value) and "\n" not in str(err.value)


def test_an_mjcfs_forcerange_times_gear_is_read():
    from vqtam.robot.plants.mujoco.file_limits import file_torque_limits

    xml = """<mujoco><worldbody><body><joint name="a" type="hinge" range="-1 1"/>
      <geom type="capsule" size="0.05 0.2" mass="1"/><body pos="0 0 0.4">
      <joint name="b" type="hinge" range="-1 1"/><geom type="sphere" size="0.05" mass="1"/>
      </body></body></worldbody><actuator>
      <motor joint="a" gear="2" forcelimited="true" forcerange="-5 5"/>
      <motor joint="b" ctrllimited="true" ctrlrange="-3 3"/></actuator></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    lim, source = file_torque_limits("arm.xml", model, ["a", "b"])
    assert np.array_equal(lim, [10.0, 3.0]) and source == "the MJCF's actuator ranges"
    bare = mujoco.MjModel.from_xml_string(xml.replace('ctrllimited="true" ctrlrange="-3 3"', ""))
    lim, why = file_torque_limits("arm.xml", bare, ["a", "b"])
    assert lim is None and "'b'" in why


# ---------------------------------------------------------------------------- CLI
@pytest.mark.parametrize(
    ("extra", "code", "said"),
    [
        ([], 2, "'UR5' has no usable torque limits"),
        (["--torque-limits", "none"], 0, "on the dynamic UR5"),
        (["--torque-limits", "150,150,150,28,28,28"], 0, "on the dynamic UR5"),
        (["--torque-limits", "1,2"], 2, "torque_limits must be 6 positive torques"),
        (["--torque-limits=0"], 2, "expected 'auto', 'none' or positive torques"),
    ],
)
def test_the_cli_option_gives_refuses_or_opts_out(tmp_path, capsys, extra, code, said):
    argv = ["teach", "--robot", "UR5", "--plant", "dynamic", "--eight", "saddle_3d"]
    argv += ["--settle-time", "0.02", "-o", str(tmp_path / "t.csv"), *extra]
    try:
        got = main(argv)
    except SystemExit as stop:  # argparse's type errors
        got = stop.code
    assert got == code
    out, err = capsys.readouterr()
    assert said in (out if code == 0 else err)
    if code:
        assert err.count("\n") == 1


def test_the_cli_refuses_torque_limits_on_a_plant_that_cannot_apply_them(tmp_path, capsys):
    argv = ["teach", "--eight", "saddle_3d", "-o", str(tmp_path / "t.csv")]
    assert main([*argv, "--torque-limits", "50"]) == 2
    assert "--torque-limits is not applied to the kinematic plant" in capsys.readouterr().err
