"""Joint speed, following error and torque saturation at every control tick (issue 16, item 2).

At 0.3 s per setpoint the quintics the plants plan peak above the PUMA 560's joint speed
limits (joint 2 at 1.9x, joint 1 at 1.4x on the dynamic arm); before, only the reading at the
end of each move was judged and the run "completed". Now every plant's plan is judged before
it is sent (``speed_policy="stop"``, the default) or stretched in time (``"scale"``), the
readings carry the peak of every tick, and the ticks at a torque limit are in the log.
"""

from __future__ import annotations

import numpy as np
import pytest

from vqtam.cli import main
from vqtam.robot import (
    DynamicArm,
    DynamicPuma,
    KinematicPuma,
    Supervisor,
    get_eight,
    read_log,
    reproduce,
)
from vqtam.robot.safety.supervisor import PUMA560_JOINT_SPEED

EIGHT = get_eight("vertical_gerono")
V = PUMA560_JOINT_SPEED


class Sequential:
    """Plays the eight's states in order (a model whose stream is as fast as the plant's)."""

    memory, n_dims_ = 1, 6

    def __init__(self, states):
        self.states, self.k = np.asarray(states), 0

    def predict_next(self, history):
        self.k += 1
        return self.states[self.k % len(self.states)]


def run(plant, policy="stop", n_steps=8, speed=V, **kw):
    sup = Supervisor(
        max_joint_speed=speed,
        speed_policy=policy,
        max_joint_step=None,
        novelty_threshold=None,
        **kw,
    )
    return reproduce(Sequential(EIGHT.cycle), plant, EIGHT.cycle[:1], n_steps, sup)


def trace_speed(plant) -> np.ndarray:
    """Peak |joint speed| per joint over the plant's recorded 1 kHz trace, rad/s."""
    if not plant.trace:
        return np.zeros(6)
    tr = np.vstack(plant.trace)
    return (np.abs(np.diff(tr, axis=0)) / plant.dt).max(axis=0)


def dynamic():
    return DynamicPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3)


def mujoco():
    pytest.importorskip("mujoco")
    from vqtam.robot.plants.mujoco import MujocoPuma

    return MujocoPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3)


PLANTS = {"dynamic": dynamic, "mujoco": mujoco}


def test_the_fast_stream_would_exceed_the_limits():
    # the premise: without a speed rule, the 0.3 s stream runs the arm above its limits
    plant = dynamic()
    log = run(plant, speed=None)
    assert log.completed and np.max(trace_speed(plant) / V) > 1.5


@pytest.mark.parametrize("kind", sorted(PLANTS))
@pytest.mark.parametrize("policy", ["stop", "scale"])
def test_the_fast_stream_never_exceeds_a_speed_limit_unreported(kind, policy):
    plant = PLANTS[kind]()
    log = run(plant, policy)
    peak = trace_speed(plant)
    over = bool(np.any(peak > V * 1.001))
    assert not over or log.stop_reason == "speed"  # above a limit only with a stop that says so
    if policy == "stop":  # refused before the first fast motion is sent
        assert log.stop_reason == "speed" and "would move joint" in log.stop_message
        assert not over
    else:  # stretched in time: every step made, within the limits, slower
        assert log.completed and not over
        assert plant.sim_time > 8 * 0.3 * 1.2
        assert log.meta["speed_policy"] == "scale"
        assert np.all(np.asarray(log.meta["peak_joint_speed_seen"]) <= V)


def test_a_measured_peak_between_readings_is_a_speed_stop():
    # the plan is not judged (a driver without planned_peak_speed): the readings' peaks are
    class Unplanned(DynamicPuma):
        planned_peak_speed = None
        limit_speed = None

    plant = Unplanned(q0=EIGHT.cycle[0], record=True, settle_time=0.3)
    log = run(plant)
    assert log.stop_reason == "speed" and log.stop_message.startswith("measured joint")
    m = plant.read()
    assert m.qd_peak is not None and np.any(m.qd_peak > V)
    assert np.all(np.abs(m.qd) <= V)  # the end of the move alone looked fine


def test_the_kinematic_plants_implied_motion_is_judged_and_scaled():
    plant = KinematicPuma(0.0, period=0.2)
    log = run(plant)
    assert log.stop_reason == "speed" and log.n_steps == 0
    plant = KinematicPuma(0.0, period=0.2)
    log = run(plant, "scale")
    assert log.completed
    step = np.abs(np.diff(log.measured, axis=0)) / np.diff(log.timestamps)[:, None]
    assert np.all(step <= V)


@pytest.mark.parametrize("kind", sorted(PLANTS))
def test_torque_saturation_is_counted_in_the_log(kind, tmp_path):
    plant = PLANTS[kind]()
    log = run(plant, speed=None)
    sat, n = log.meta["torque_saturated_steps"], log.meta["physics_steps"]
    assert 0 < sat < n == plant.n_steps
    path = tmp_path / "log.npz"
    log.save(path)
    assert read_log(path).meta["torque_saturated_steps"] == sat


def test_the_dynamic_pumas_torque_limits_are_the_cited_ones_and_clip():
    from vqtam.robot.plants.mujoco.model import PUMA_TORQUE_LIMITS

    plant = dynamic()
    assert np.array_equal(plant.torque_limits, PUMA_TORQUE_LIMITS)
    unlimited = DynamicPuma(q0=EIGHT.cycle[0], settle_time=0.3, torque_limits=None)
    run(unlimited, speed=None)
    run(plant, speed=None)
    assert unlimited.saturated_steps == 0 and plant.saturated_steps > 0


def test_other_arms_get_no_invented_torque_limits():
    with pytest.raises(ValueError, match="'UR5' has no usable torque limits"):
        DynamicArm("UR5", settle_time=0.01)
    assert DynamicArm("UR5", settle_time=0.01, torque_limits=None).torque_limits is None
    assert np.array_equal(DynamicArm("UR5", torque_limits=150.0).torque_limits, [150.0] * 6)
    with pytest.raises(ValueError, match="torque_limits must be 6 positive torques"):
        DynamicArm("UR5", torque_limits=[1, 2, 3, 4, 5, -6])
    with pytest.raises(ValueError, match="speed_policy"):
        Supervisor(speed_policy="slow")


def test_the_cli_scales_or_stops_the_fast_stream_and_reports_saturation(tmp_path, capsys):
    traj, model = tmp_path / "eight.csv", tmp_path / "model.npz"
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(traj)]) == 0
    assert main(["fit", str(traj), "--cyclic", "-o", str(model)]) == 0
    base = ["reproduce", str(model), "--plant", "dynamic", "--settle-time", "0.3", "--steps", "8"]
    capsys.readouterr()
    main([*base, "--max-speed-deg", "puma", "-o", str(tmp_path / "a.csv")])
    out = capsys.readouterr().out
    assert "stop: speed" in out and "torque at a limit in" in out
    main(
        [
            *base,
            "--max-speed-deg",
            "puma",
            "--speed-policy",
            "scale",
            "-o",
            str(tmp_path / "b.csv"),
        ]
    )
    out = capsys.readouterr().out
    assert "stop: completed" in out
    log = read_log(tmp_path / "b.csv")
    assert np.all(np.asarray(log.meta["peak_joint_speed_seen"]) <= V)
