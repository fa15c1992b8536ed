"""Arm models by name (vqtam.robot.plants.arms): the toolbox's DH and rtb-data URDF models."""

import numpy as np
import pytest

from vqtam.robot import puma560
from vqtam.robot.plants.arms import (
    ARM_NAMES,
    ArmUnavailableError,
    arm_name,
    joint_limits,
    nominal_pose,
    resolve_arm,
)


@pytest.mark.parametrize(("name", "n"), [("Puma560", 6), ("panda", 7), ("UR5", 6), ("LWR4", 7)])
def test_names_resolve_to_toolbox_dh_models(name, n):
    robot = resolve_arm(name)
    assert robot.n == n and type(robot).__name__ == arm_name(robot)
    assert resolve_arm(name) is robot  # shared instance
    fresh = resolve_arm(name, copy=True)
    assert fresh is not robot and arm_name(fresh) == arm_name(robot)
    q = nominal_pose(robot)
    assert np.allclose(fresh.fkine(q).A, robot.fkine(q).A)


def test_the_puma_is_the_package_wide_puma():
    assert resolve_arm("Puma560") is puma560()
    assert resolve_arm("puma") is puma560()
    assert np.array_equal(nominal_pose(puma560()), puma560().qn)


def test_a_model_object_is_returned_as_it_is():
    from roboticstoolbox.models.DH import UR3

    robot = UR3()
    assert resolve_arm(robot) is robot and arm_name(robot) == "UR3"


def test_urdf_models_shipped_with_rtb_data_build_offline():
    robot = resolve_arm("urdf:Puma560")
    assert robot.n == 6 and arm_name(robot) == "urdf:Puma560"
    assert np.all(np.isfinite(joint_limits(robot)))


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(ValueError, match="robot must be one of Puma560, Panda") as info:
        resolve_arm("Pumma")
    assert "'Pumma'" in str(info.value) and "urdf:LBR" in str(info.value)
    assert "\n" not in str(info.value)


def test_network_urdf_models_are_refused_in_one_line():
    with pytest.raises(ArmUnavailableError, match="network.*use the DH model 'UR5'") as info:
        resolve_arm("urdf:UR5")
    assert "\n" not in str(info.value) and isinstance(info.value, ValueError)


def test_a_model_that_fails_to_build_is_one_line(monkeypatch):
    from roboticstoolbox.models import DH

    def broken():
        raise FileNotFoundError("no such file: meshes/link1.stl\nsecond line")

    monkeypatch.setattr(DH, "KR5", broken)
    with pytest.raises(ArmUnavailableError, match=r"'KR5' cannot be built: FileNotF") as info:
        resolve_arm("KR5", copy=True)
    assert "second line" not in str(info.value)


@pytest.mark.parametrize("bad", [None, 3, b"Panda", object()])
def test_not_a_name_nor_a_model_is_a_type_error(bad):
    with pytest.raises(TypeError, match="robot must be a name"):
        resolve_arm(bad)


def test_joint_limits_are_finite_and_ordered():
    for name in ("Puma560", "Panda", "UR5"):
        lim = joint_limits(resolve_arm(name))
        assert lim.shape == (2, resolve_arm(name).n)
        assert np.all(np.isfinite(lim)) and np.all(lim[1] > lim[0])
        q = nominal_pose(resolve_arm(name))
        assert np.all((q >= lim[0]) & (q <= lim[1]))


def test_every_listed_name_is_known():
    assert len(set(ARM_NAMES)) == len(ARM_NAMES)
    for name in ARM_NAMES:
        assert arm_name(name) == name
