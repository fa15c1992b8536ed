"""``vqtam robot-xml`` (issue 16, item 6): the MJCF of the simulated PUMA 560 loads back in
MuJoCo with the properties the docs state (torque limits as forcerange, adjacent-link contact
exclusions, the integrator, friction), and is the model the plant simulates."""

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from vqtam.cli import main  # noqa: E402
from vqtam.robot.plants.mujoco.model import PUMA_TORQUE_LIMITS, puma560_model  # noqa: E402


def test_robot_xml_writes_a_model_that_loads_back(tmp_path, capsys):
    out = tmp_path / "puma.xml"
    assert main(["robot-xml", "-o", str(out), "--friction", "--obstacle", "floor:z=0.1"]) == 0
    assert "mujoco.viewer" in capsys.readouterr().out
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nu == m.njnt == 6
    assert np.allclose(m.actuator_forcerange[:, 1], PUMA_TORQUE_LIMITS)
    assert np.allclose(m.actuator_ctrlrange[:, 1], PUMA_TORQUE_LIMITS)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    pairs = {
        tuple(sorted((int(a), int(b))))
        for a, b in zip(m.exclude_signature >> 16, m.exclude_signature & 0xFFFF, strict=True)
    }
    links = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{i}") for i in range(1, 7)]
    assert pairs == {tuple(sorted((links[i], links[i + 1]))) for i in range(5)}
    assert m.dof_frictionloss[1] > 0 and m.dof_damping[1] > 0
    ref = puma560_model(friction=True, obstacles=["floor:z=0.1"])
    assert np.allclose(m.body_mass, ref.body_mass) and np.allclose(m.jnt_range, ref.jnt_range)
    assert np.allclose(m.dof_frictionloss, ref.dof_frictionloss)


def test_robot_xml_refuses_another_suffix(tmp_path, capsys):
    assert main(["robot-xml", "-o", str(tmp_path / "puma.txt")]) == 2
    assert "must end in .xml" in capsys.readouterr().err
