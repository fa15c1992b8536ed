"""docs/robot.md's MuJoCo obstacle examples do what their text says: they stop near the
obstacle (issue 18: the old sphere never came near the arm, ``min_distance inf``)."""

import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("roboticstoolbox")

DOC = (Path(__file__).resolve().parents[1] / "docs" / "robot.md").read_text()


def _mujoco_section() -> str:
    start = DOC.index("## The MuJoCo PUMA 560")
    return DOC[start : DOC.index("\n## ", start + 1)]


def test_the_examples_name_the_same_obstacle_and_clearance():
    text = _mujoco_section()
    python = re.search(r'obstacles=\["(sphere:[^"]+)"\],\s*clearance=([0-9.]+)', text)
    cli = re.search(r"--plant mujoco --obstacle (sphere:\S+) --link-radius ([0-9.]+)", text)
    assert python and cli
    assert python.groups() == cli.groups()


@pytest.mark.slow
def test_the_python_example_stops_near_the_obstacle():
    import vqtam
    from vqtam.robot import KinematicPuma, get_eight, reproduce, teach
    from vqtam.robot.plants.mujoco import MujocoPuma

    text = _mujoco_section()
    spec, clearance = re.search(
        r'obstacles=\["(sphere:[^"]+)"\],\s*clearance=([0-9.]+)', text
    ).groups()
    eight = get_eight("vertical_gerono")  # as the README's quick start
    taught = teach(KinematicPuma(tracking_std_deg=0.5, random_state=0), eight.joints)
    model = vqtam.TrajectoryModel(memory=2, random_state=0).fit(taught, cyclic=True)
    plant = MujocoPuma(
        payload_kg=2.0, obstacles=[spec], clearance=float(clearance), q0=eight.joints[0]
    )
    log = reproduce(model, plant, model.start_histories_[0], 8)
    assert log.stop_reason == "collision", log.stop_message
    assert 0 < log.n_steps < 8  # on the way, not at the start
    assert np.isfinite(plant.min_distance)
    assert 0.0 < plant.min_distance <= float(clearance)
