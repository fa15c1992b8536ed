"""A driver's command that blocks or raises, and a driver's read that lies (docs/faults.md).

The loop calls a driver's ``command``/``track`` under the command deadline
(:class:`vqtam.robot.loop.watchdog.Watchdog`): a command that never returns stops the run within
its step (``command_timeout``), the arm is held (under the same deadline, on a fresh thread)
and the log is written; one that is slow but inside the deadline is not a fault. A read that
lies is caught by a rule: an echo of the setpoint (``echoed_measurement``), a repeated or
older timestamp (``stale_measurement``), joints beyond the limits (``joint_limit``).
"""

import threading
import time

import numpy as np
import pytest

from robot_faults import FaultDriver, Replay, check_stop
from vqtam.robot import (
    DynamicPuma,
    KinematicPuma,
    Measurement,
    Supervisor,
    get_eight,
    reproduce,
)
from vqtam.robot.loop.dense import reproduce_dense
from vqtam.robot.loop.watchdog import Watchdog, is_simulator

EIGHT = get_eight("vertical_gerono")
K = 3
DEG = np.pi / 180


class CommandFault(FaultDriver):
    """A driver whose command (or track) misbehaves from command number ``at_command`` on."""

    def __init__(self, inner, how, at_command=K + 1, delay=0.0, hold_blocks=False):
        super().__init__(inner)
        self.how, self.at_command, self.delay = how, at_command, delay
        self.hold_blocks = hold_blocks
        self.commands = 0

    def _maybe_fail(self):
        n = self.commands
        self.commands += 1
        if n < self.at_command:
            return
        if self.how == "block":
            self.released.wait(30.0)
        elif self.how == "raise":
            raise ConnectionResetError("the controller closed the connection")
        elif self.how == "slow":
            time.sleep(self.delay)

    def command(self, setpoint):
        self._maybe_fail()
        super().command(setpoint)

    def track(self, q_ref, qd_ref=None, qdd_ref=None):
        self._maybe_fail()
        super().track(q_ref, qd_ref, qdd_ref)

    def hold(self, setpoint):
        self.holds.append(np.array(setpoint, dtype=float))
        if self.hold_blocks:
            self.released.wait(30.0)
        else:
            self.inner.hold(setpoint)

    def sent_after_fault(self):
        return 0  # the faulty command is the last one the loop sent


def sparse(drv, tmp_path, sup, n_steps=8):
    model = Replay(EIGHT.cycle)
    path = tmp_path / "log.csv"
    t0 = time.perf_counter()
    log = reproduce(model, drv, model.start(), n_steps, sup, log_path=path)
    return log, path, time.perf_counter() - t0


def test_a_command_that_blocks_forever_stops_the_run_within_its_step(tmp_path):
    drv = CommandFault(KinematicPuma(0.5, random_state=1), "block")
    try:
        log, path, took = sparse(drv, tmp_path, Supervisor(command_timeout=0.2))
        # command 0 is the move to the start: the one of step K blocks
        check_stop(log, path, drv, "command_timeout", K)
        assert "had not returned after 0.2 s" in log.stop_message
        assert np.array_equal(log.rejected_setpoint, EIGHT.cycle[(K + 1) % 8])
        assert took < 2.0  # the deadline, the hold, the log: never the 30 s of the driver
    finally:
        drv.released.set()


def test_a_command_that_blocks_at_the_start_stops_before_any_step(tmp_path):
    drv = CommandFault(KinematicPuma(0.5, random_state=1), "block", at_command=0)
    try:
        log, path, took = sparse(drv, tmp_path, Supervisor(command_timeout=0.2))
        assert log.stop_reason == "command_timeout" and log.n_steps == 0
        assert log.stop_message.startswith("at the start") and took < 2.0
        assert len(drv.holds) == 1
    finally:
        drv.released.set()


def test_a_hold_that_blocks_too_still_writes_the_log(tmp_path):
    drv = CommandFault(KinematicPuma(0.5, random_state=1), "block", hold_blocks=True)
    try:
        log, path, took = sparse(drv, tmp_path, Supervisor(command_timeout=0.2))
        assert log.stop_reason == "command_timeout" and log.stop_step == K
        assert "holding the last safe setpoint failed (the plant's hold() had not returned" in (
            log.stop_message
        )
        assert np.all(np.isnan(log.held_setpoint)) and path.exists() and took < 2.0
    finally:
        drv.released.set()


def test_a_command_that_raises_is_a_stop_under_the_watchdog_too(tmp_path):
    drv = CommandFault(KinematicPuma(0.5, random_state=1), "raise")
    log, path, _ = sparse(drv, tmp_path, Supervisor(command_timeout=0.5))
    check_stop(log, path, drv, "plant_error", K)
    assert "ConnectionResetError: the controller closed the connection" in log.stop_message


def test_a_slow_command_inside_the_deadline_is_not_a_fault(tmp_path):
    drv = CommandFault(KinematicPuma(0.5, random_state=1), "slow", at_command=0, delay=0.05)
    log, _, _ = sparse(drv, tmp_path, Supervisor(command_timeout=0.5))
    assert log.completed and log.n_steps == 8 and not drv.holds


def test_a_track_that_blocks_stops_the_dense_loop_within_its_tick(tmp_path):
    q0 = EIGHT.cycle[0]
    drv = CommandFault(DynamicPuma(q0=q0), "block", at_command=50)
    model = Replay(np.linspace(q0, q0 + 0.05, 200), memory=2)
    try:
        log = reproduce_dense(
            model,
            drv,
            model.start(),
            0.2,
            supervisor=Supervisor(command_timeout=0.2, max_joint_speed=None),
            move_to_start=False,
            log_path=tmp_path / "log.csv",
        )
        assert log.stop_reason == "command_timeout" and log.n_steps == 50
        assert len(drv.holds) == 1 and (tmp_path / "log.csv").exists()
    finally:
        drv.released.set()


def test_simulators_are_called_directly_drivers_through_the_watchdog():
    assert is_simulator(KinematicPuma(), "read", "command", "track", "hold")
    assert is_simulator(DynamicPuma(), "read", "command", "track", "hold")
    drv = FaultDriver(KinematicPuma())
    assert not is_simulator(drv, "read") and not is_simulator(drv, "command")
    w = Watchdog(drv, 1.0, 1.0)
    assert not w.direct and not w.direct_command
    w.close()
    w = Watchdog(KinematicPuma(), 1.0, 1.0)
    assert w.direct and w.direct_command


def test_the_watchdog_passes_results_and_errors_of_a_command():
    w = Watchdog(FaultDriver(KinematicPuma()), None, 0.5)
    box = []
    assert w.write(box.append, 1) and box == [1]
    with pytest.raises(KeyError):
        w.write({}.__getitem__, "x")
    gate = threading.Event()
    t0 = time.perf_counter()
    assert not w.write(gate.wait, 10.0)
    assert 0.5 <= time.perf_counter() - t0 < 1.0 and w.expired
    assert not w.write(box.append, 2) and box == [1]  # expired: nothing more is sent
    gate.set()
    w.close()


# ---------------------------------------------------------------------------- lying reads
def echo(driver, m):
    """A driver that returns the setpoint it was sent, not its encoders (the arm not moving)."""
    return Measurement(driver.sent[-1][1].copy(), m.timestamp)


def test_a_read_that_echoes_the_command_is_caught(tmp_path):
    drv = FaultDriver(KinematicPuma(0.5, random_state=1), echo, at=K + 1)
    log, path, _ = sparse(drv, tmp_path, Supervisor())
    # three exact echoes: the readings of steps K, K + 1 and K + 2 (the third is rejected)
    check_stop(log, path, drv, "echoed_measurement", K + 2, after=2)
    assert "exactly on every joint, in 3 consecutive readings" in log.stop_message


def test_an_honest_ideal_arm_is_not_an_echo(tmp_path):
    drv = FaultDriver(KinematicPuma(0.0, random_state=1))  # reads its setpoints exactly
    log, _, _ = sparse(drv, tmp_path, Supervisor())
    assert log.completed


def test_an_echo_with_a_tiny_offset_is_not_an_echo_but_tracking_sees_a_stalled_arm(tmp_path):
    # the boundary of "exactly": 1e-12 rad off the setpoint is a plausible encoder; a driver
    # that lies so is left to the tracking bound, which sees nothing (it claims to be there),
    # so the echo rule is the one that can tell; this documents the limit of what it sees
    def near(driver, m):
        return Measurement(driver.sent[-1][1] + 1e-12, m.timestamp)

    drv = FaultDriver(KinematicPuma(0.5, random_state=1), near, at=K + 1)
    log, _, _ = sparse(drv, tmp_path, Supervisor())
    assert log.completed


@pytest.mark.parametrize("lag", [0.0, -0.5])
def test_a_read_with_stale_timestamps_is_caught(tmp_path, lag):
    # fresh joints, but the timestamp repeats (lag 0) or goes back (lag -0.5 s)
    def stale(driver, m):
        return Measurement(m.q, driver.readings[-1].timestamp + lag)

    drv = FaultDriver(KinematicPuma(0.5, random_state=1), stale, at=K + 1)
    log, path, _ = sparse(drv, tmp_path, Supervisor())
    check_stop(log, path, drv, "stale_measurement", K)


@pytest.mark.parametrize(("beyond_deg", "stops"), [(-2.1, False), (-1.9, True), (5.0, True)])
def test_a_read_beyond_the_joint_limits_is_caught_at_the_margin(tmp_path, beyond_deg, stops):
    # joint 2 read at its upper limit + beyond_deg (the margin is 2 deg)
    def beyond(driver, m):
        q = np.array(m.q)
        q[1] = driver.qlim[1][1] + beyond_deg * DEG
        return Measurement(q, m.timestamp)

    drv = FaultDriver(KinematicPuma(0.5, random_state=1), beyond, at=K + 1)
    log, path, _ = sparse(drv, tmp_path, Supervisor(max_joint_step=None, frozen_readings=None))
    if stops:
        check_stop(log, path, drv, "joint_limit", K)
        assert "measured joint 2" in log.stop_message
    else:
        assert log.stop_reason != "joint_limit"


def test_a_dense_driver_that_echoes_its_reference_is_caught_within_three_ticks():
    q0 = EIGHT.cycle[0]
    model = Replay(np.linspace(q0, q0 + 0.05, 200), memory=2)
    drv = FaultDriver(DynamicPuma(q0=q0), echo, at=100)
    log = reproduce_dense(
        model,
        drv,
        model.start(),
        0.15,
        supervisor=Supervisor(max_joint_speed=None),
        move_to_start=False,
    )
    # reads 100, 101, 102 echo the reference exactly: the third is rejected at tick 102
    assert log.stop_reason == "echoed_measurement" and log.n_steps == 102
    assert len(drv.holds) == 1
