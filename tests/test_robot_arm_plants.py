"""Kinematic and dynamic plants for any arm; the PUMA classes as presets, results unchanged."""

import numpy as np
import pytest

from vqtam.robot import (
    ArmUnavailableError,
    DynamicArm,
    DynamicPuma,
    KinematicArm,
    KinematicPuma,
    get_eight,
    puma560,
    teach,
)
from vqtam.robot.plants.arms import joint_limits, nominal_pose, resolve_arm

# recorded from the PUMA classes before they became presets (commit 3f122c9), same seeds
_DYNAMIC_LAST = [0.2685403107478978, 0.12395455929767302, -2.9679356229438945,
                 0.2713514543107339, 1.2935357852237304, -0.07416996260641781]  # fmt: skip
_PD_TRACK = [0.01366199438080643, 0.4491970856517657, -3.167433819566531,
             0.01512169446342858, 1.1435142273725605, -0.00808120885355372]  # fmt: skip
_KINEMATIC_ROW1 = [0.24306266123090067, 0.7682847022911918, -3.340396791130677,
                   0.3375385076249474, 1.015647236492226, -0.17002886420991506]  # fmt: skip


def test_kinematic_puma_gives_the_numbers_it_gave_before():
    e = get_eight("vertical_gerono")
    states = teach(KinematicPuma(tracking_std_deg=0.5, random_state=3), e.joints)
    assert np.allclose(states[1], _KINEMATIC_ROW1, rtol=0, atol=1e-14)
    generic = teach(KinematicArm("Puma560", tracking_std_deg=0.5, random_state=3), e.joints)
    assert np.array_equal(states, generic)
    # the oracle: the setpoint plus the plant's own normal draws, one per joint
    rng = np.random.default_rng(3)
    assert np.array_equal(states[0], e.joints[0] + rng.normal(0, np.deg2rad(0.5), 6))


def test_dynamic_puma_gives_the_numbers_it_gave_before():
    e = get_eight("vertical_gerono")
    kw = dict(payload_kg=2.0, mass_error_pct=10, friction=True, settle_time=0.05)
    states = teach(DynamicPuma(**kw, q0=e.joints[0], torque_limits=None), e.joints[:4])
    # (torque_limits=None: the numbers before the motors had torque limits, issue 16)
    assert np.allclose(states[-1], _DYNAMIC_LAST, rtol=0, atol=1e-14)
    same = teach(DynamicArm("Puma560", **kw, q0=e.joints[0], torque_limits=None), e.joints[:4])
    assert np.array_equal(states, same)
    limited = teach(DynamicPuma(**kw, q0=e.joints[0]), e.joints[:4])
    assert not np.allclose(limited[-1], _DYNAMIC_LAST, atol=1e-3)  # 50 ms moves saturate
    p = DynamicPuma(controller="pd_gravity", settle_time=0.03, q0=e.joints[0], torque_limits=None)
    p.track(np.linspace(e.joints[0], e.joints[1], 20))
    assert np.allclose(p.read().q, _PD_TRACK, rtol=0, atol=1e-14)


def test_presets_keep_their_names_and_the_shared_puma():
    assert repr(KinematicPuma(random_state=0)).startswith("KinematicPuma(")
    assert repr(DynamicPuma()).startswith("DynamicPuma(payload_kg=0.0")
    assert KinematicPuma().robot is puma560() and DynamicPuma().robot is puma560()
    assert "perturbed Puma560" == DynamicPuma(payload_kg=1).arm.name


@pytest.mark.parametrize(("name", "n"), [("Panda", 7), ("UR5", 6), ("LWR4", 7)])
def test_a_kinematic_arm_has_the_models_joints_and_limits(name, n):
    plant = KinematicArm(name, tracking_std_deg=0.0)
    assert plant.n_joints == n and plant.robot is resolve_arm(name)
    assert np.array_equal(plant.qlim, joint_limits(resolve_arm(name)))
    assert np.array_equal(plant.read().q, nominal_pose(resolve_arm(name)))
    q = plant.read().q + 0.05
    plant.command(q)
    assert np.array_equal(plant.read().q, q) and plant.read().timestamp == 1.0
    bad = plant.qlim[1] + 0.01
    with pytest.raises(ValueError, match="setpoint joint 1 = .* outside its limits"):
        plant.command(bad)
    with pytest.raises(ValueError, match=f"shape \\({n},\\)"):
        plant.command(np.zeros(n + 1))


@pytest.mark.parametrize("name", ["Panda", "UR5"])
def test_a_dynamic_arm_settles_on_the_setpoint(name):
    lim = "auto" if name == "Panda" else None  # the UR5's model has no torque limits
    plant = DynamicArm(name, settle_time=0.4, torque_limits=lim)
    q0 = plant.read().q
    target = q0 + np.deg2rad(8.0) * np.sign(np.arange(plant.n_joints) % 2 - 0.5)
    plant.command(target)
    m = plant.read()
    assert m.q.shape == (plant.n_joints,) and abs(m.timestamp - 0.4) < 1e-9
    assert np.rad2deg(np.abs(m.q - target).max()) < 0.05  # nominal arm: computed torque exact
    heavy = DynamicArm(name, settle_time=0.4, payload_kg=3.0, torque_limits=lim)
    heavy.command(target)
    err = np.rad2deg(np.abs(heavy.read().q - target).max())
    assert 0.05 < err < 5.0  # the unknown payload shows, the controller still tracks


def test_the_ur5_gets_rotor_inertia_where_its_model_has_none():
    plant = DynamicArm("UR5", torque_limits=None)  # its model has no torque limits
    assert np.linalg.cond(plant.nominal.inertia(plant.read().q)) < 1e6
    assert all(link.Jm * link.G**2 >= 0.01 - 1e-12 for link in plant.arm.links)
    assert all(link.Jm == 0 for link in resolve_arm("UR5").links)  # the shared model untouched
    with pytest.raises(np.linalg.LinAlgError):
        DynamicArm("UR5", armature=0.0, settle_time=0.01, torque_limits=None).command(
            plant.read().q
        )


def test_a_model_object_is_copied_not_changed():
    from roboticstoolbox.models.DH import UR3

    model = UR3()
    masses = [link.m for link in model.links]
    plant = DynamicArm(model, payload_kg=1.0, mass_error_pct=20, settle_time=0.01,
                       torque_limits=None)  # fmt: skip
    assert plant.robot is model and [link.m for link in model.links] == masses
    assert plant.arm.links[1].m == pytest.approx(1.2 * masses[1])


def test_an_arm_without_masses_is_one_clear_error():
    with pytest.raises(ArmUnavailableError, match="'KR5' has no dynamic parameters"):
        DynamicArm("KR5")
    with pytest.raises(ValueError, match="robot must be one of"):
        KinematicArm("R2D2")


def test_make_plant_builds_presets_or_arm_plants(monkeypatch):
    from vqtam.robot import make_plant
    from vqtam.robot import plant as plant_module

    assert type(make_plant("kinematic")) is KinematicPuma
    assert type(make_plant("dynamic", robot="puma560")) is DynamicPuma
    p = make_plant("kinematic", robot="UR5", tracking_std_deg=0.0)
    assert type(p) is KinematicArm and p.robot_name == "UR5"
    # a plant registered for one arm only gets the robot as a keyword, and judges it
    monkeypatch.setitem(
        plant_module.PLANTS, "one_arm", "vqtam.robot.plants.kinematic:KinematicArm"
    )
    assert make_plant("one_arm", robot="Panda").n_joints == 7
    with pytest.raises(ValueError, match="plant must be one of"):
        make_plant("hydraulic", robot="Panda")
