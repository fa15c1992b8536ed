"""A stop is a stop (issue 16, item 3): the start checked before anything is sent, the move to
it a checked move, non-finite limits refused, SIGTERM/SIGHUP held and logged, a held arm held.

Each test is an attack that failed on the code before: a start 10 deg beyond joint 2's limit
was sent to the driver, the move to the start skipped the step rule, a NaN in ``qlim``
switched the joint-limit rule off, SIGTERM ended ``vqtam reproduce`` with no hold and no log.
"""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot_faults import FaultDriver, Replay
from vqtam.robot import (
    KinematicPuma,
    Measurement,
    Plant,
    Supervisor,
    get_eight,
    read_log,
    reproduce,
)
from vqtam.robot.files import journal_path
from vqtam.robot.loop.start import start_path
from vqtam.robot.plants.kinematics import arm_points, puma560
from vqtam.robot.safety.supervisor import PUMA560_JOINT_SPEED

EIGHT = get_eight("vertical_gerono")
DEG = np.pi / 180


class Trusting(Plant):
    """A driver that sends whatever it is given (no limits of its own) and records it."""

    def __init__(self, q0, qlim=None):
        self.q = np.array(q0, dtype=float)
        self._qlim = puma560().qlim if qlim is None else np.asarray(qlim, dtype=float)
        self.sent, self.holds, self.t = [], [], 0.0

    n_joints = 6
    exact_readings = True  # an ideal arm: its readings are its setpoints (no echo rule)

    @property
    def qlim(self):
        return self._qlim

    def command(self, setpoint):
        self.sent.append(np.array(setpoint, dtype=float))
        self.q = np.array(setpoint, dtype=float)

    def hold(self, setpoint):
        self.holds.append(np.array(setpoint, dtype=float))

    def read(self, timeout=None):
        self.t += 0.1
        return Measurement(self.q.copy(), self.t)


def beyond_joint_2():
    """The eight's start with joint 2 10 deg beyond its upper limit."""
    start = EIGHT.cycle[0].copy()
    start[1] = puma560().qlim[1, 1] + 10 * DEG
    return start


# ---------------------------------------------------------------------------- the start
def test_a_start_beyond_a_limit_is_never_sent():
    start = beyond_joint_2()
    drv = Trusting(EIGHT.cycle[0])
    log = reproduce(Replay(EIGHT.cycle, memory=1), drv, start[None, :], 4, Supervisor())
    assert log.stop_reason == "joint_limit" and log.n_steps == 0
    assert "joint 2" in log.stop_message and "before anything was sent" in log.stop_message
    assert drv.sent == [] and drv.holds == []  # nothing reached the driver, not even a hold
    assert np.array_equal(log.rejected_setpoint, start)
    assert np.all(np.isnan(log.held_setpoint))


def test_a_start_inside_an_obstacle_is_never_sent():
    start = EIGHT.cycle[0]
    tool = arm_points(start, puma560())[0][-1]
    ball = f"sphere:{tool[0]},{tool[1]},{tool[2]},0.03"
    drv = Trusting(start)
    log = reproduce(
        Replay(EIGHT.cycle, memory=1), drv, start[None, :], 4, Supervisor(obstacles=[ball])
    )
    assert log.stop_reason == "collision" and drv.sent == [] and drv.holds == []
    assert "the start" in log.stop_message


def test_the_move_to_the_start_keeps_to_the_step_bound():
    # the arm is 100 deg from the start on joint 1: the move there is cut into steps within
    # the bound, each checked; before, the whole 100 deg went out as one setpoint
    start = EIGHT.cycle[0]
    here = start.copy()
    here[0] -= 100 * DEG
    drv = Trusting(here)
    bound = 25 * DEG  # the eight's own steps are up to 15 deg
    sup = Supervisor(max_joint_step=bound, novelty_threshold=None)
    log = reproduce(Replay(EIGHT.cycle, memory=1), drv, start[None, :], 3, sup)
    assert log.completed, log.stop_message
    n_move = len(drv.sent) - log.n_steps
    moves = np.vstack([here, *drv.sent[:n_move]])
    assert n_move >= 4 and np.allclose(moves[-1], start)
    assert np.abs(np.diff(moves, axis=0)).max() <= bound + 1e-12


def test_the_move_to_the_start_is_stopped_by_an_obstacle_on_its_way():
    # start and arm are both clear; the straight move between them passes through a sphere
    start = EIGHT.cycle[0]
    here = start.copy()
    here[0] -= 60 * DEG
    mid = start.copy()
    mid[0] -= 30 * DEG
    p = arm_points(mid, puma560())[0][-1]
    ball = f"sphere:{p[0]},{p[1]},{p[2]},0.02"
    drv = Trusting(here)
    sup = Supervisor(obstacles=[ball], max_joint_step=5 * DEG, novelty_threshold=None)
    log = reproduce(Replay(EIGHT.cycle, memory=1), drv, start[None, :], 3, sup)
    assert log.stop_reason == "collision" and "move there" in log.stop_message
    assert drv.sent and not any(np.allclose(s, start) for s in drv.sent)
    assert np.allclose(drv.holds[-1], drv.sent[-1])  # held at the last accepted setpoint


def test_start_path_is_one_setpoint_when_already_there():
    sup = Supervisor(max_joint_step=DEG)
    sup.reset(KinematicPuma(0.0), None, EIGHT.cycle[0], None)
    path = start_path(sup, EIGHT.cycle[0], EIGHT.cycle[0], 1.0)
    assert path.shape == (1, 6) and np.array_equal(path[0], EIGHT.cycle[0])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-3, 3), min_size=6, max_size=6),
    st.lists(st.floats(-3, 3), min_size=6, max_size=6),
    st.floats(0.1, 30),
    st.one_of(st.none(), st.floats(0.01, 2.0)),
)
def test_start_path_keeps_every_step_within_the_bounds(here, start, step_deg, period):
    here, start = np.array(here), np.array(start)
    sup = Supervisor(max_joint_step=step_deg * DEG, max_joint_speed=PUMA560_JOINT_SPEED)
    sup.reset(KinematicPuma(0.0), None, start, None)
    path = start_path(sup, here, start, period)
    bound = np.full(6, step_deg * DEG)
    if period is not None:
        bound = np.minimum(bound, PUMA560_JOINT_SPEED * period)
    steps = np.abs(np.diff(np.vstack([here, path]), axis=0))
    assert np.array_equal(path[-1], start) and np.all(steps <= bound)
    assert len(path) <= max(1, int(np.ceil(np.max(np.abs(start - here) / bound)))) + 1


def test_a_faulty_reading_of_where_the_arm_is_stops_before_anything_is_sent():
    drv = FaultDriver(
        KinematicPuma(0.5, random_state=0), lambda d, m: None, at=0, fault_where=True
    )
    model = Replay(EIGHT.cycle)
    log = reproduce(model, drv, model.start(), 4, Supervisor(timeout=None))
    assert log.stop_reason == "feedback_timeout" and drv.sent == [] and drv.holds == []


# ---------------------------------------------------------------------------- limits
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_limit_is_refused_in_one_line(bad):
    qlim = puma560().qlim.copy()
    qlim[1, 1] = bad
    drv = Trusting(EIGHT.cycle[0], qlim)
    with pytest.raises(ValueError, match=r"plant.qlim: joint 2's upper limit is (nan|inf)") as e:
        reproduce(Replay(EIGHT.cycle, memory=1), drv, beyond_joint_2()[None, :], 4, Supervisor())
    assert "\n" not in str(e.value) and drv.sent == []


def test_empty_limits_are_refused():
    qlim = puma560().qlim.copy()
    qlim[0, 3] = qlim[1, 3]
    with pytest.raises(ValueError, match="joint 4's limits .* are empty"):
        Supervisor().reset(Trusting(EIGHT.cycle[0], qlim), None, EIGHT.cycle[0], None)


# ---------------------------------------------------------------------------- signals
@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from vqtam.cli import main

    folder = tmp_path_factory.mktemp("stop")
    traj = folder / "eight.csv"
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(traj)]) == 0
    model = folder / "model.npz"
    assert main(["fit", str(traj), "--cyclic", "-o", str(model)]) == 0
    return model


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_a_stop_signal_holds_the_arm_and_writes_the_log(sig, model_file, tmp_path):
    log_path = tmp_path / "run.csv"
    cli = "import sys; from vqtam.cli import main; sys.exit(main())"
    argv = [sys.executable, "-c", cli, "reproduce", str(model_file), "-o", str(log_path)]
    argv += ["--plant", "dynamic", "--settle-time", "0.3", "--steps", "200000"]
    signum = getattr(signal, sig)
    # the run takes only signals left at their default: under `nohup` (SIGHUP ignored, and
    # inherited) it would rightly keep running, so the child starts with the default action
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signum, signal.SIG_DFL),
    )
    journal = journal_path(log_path)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and journal.read_text().count("\n") > 20:
                break  # the loop is running: steps are being journaled
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        os.kill(proc.pid, getattr(signal, sig))
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + getattr(signal, sig), err
    assert sig in err
    log = read_log(log_path)  # written, and the journal removed
    assert not journal.exists()
    assert log.stop_reason == "interrupted" and sig in log.stop_message
    assert 0 < log.n_steps < 200000
    assert np.allclose(log.held_setpoint, log.setpoints[-1])  # held at the last safe setpoint


# ---------------------------------------------------------------------------- the hold
def test_a_mujoco_arm_stopped_inside_an_obstacle_is_held():
    # the plant's own obstacle (the supervisor knows none) sits on link 3 at the start: the
    # first physics step stops the arm; before, the contacts of the "held" arm threw it 150 deg
    pytest.importorskip("mujoco")
    from vqtam.robot.plants.mujoco import MujocoPuma

    start = EIGHT.cycle[0]
    c = arm_points(start, puma560())[0][-2]
    plant = MujocoPuma(obstacles=[f"sphere:{c[0]},{c[1]},{c[2]},0.08"], q0=start)
    sup = Supervisor(limit_margin=None, max_joint_step=None, novelty_threshold=None)
    log = reproduce(Replay(EIGHT.cycle), plant, Replay(EIGHT.cycle).start(), 4, sup)
    assert log.stop_reason == "collision" and log.n_steps == 0
    plant.hold(start)  # and held again, as long as the operator wants
    assert np.rad2deg(np.abs(plant.data.qpos - start)).max() < 1.0
