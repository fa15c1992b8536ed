"""Fault-injecting robot drivers for the fault table's tests (docs/faults.md, "Robot faults").

:class:`FaultDriver` wraps a simulated plant and records every call the loop makes, so a test
can check what reached the arm after the fault; ``fault(driver, measurement)`` replaces the
reading from read number ``at`` on (read 0 is the start when the loop moves there first). A
read before the first command (the loop's reading of where the arm is, before the move to the
start) is not numbered: it is healthy unless ``fault_where`` is set.
:class:`Replay` is a perfect model of a cycle of states (its setpoints are known exactly).
"""

from __future__ import annotations

import threading

import numpy as np

from vqtam.robot import Measurement, Plant, read_log
from vqtam.robot.files import journal_path


class FaultDriver(Plant):
    """A plant whose readings turn faulty from read ``at`` on (``fault(driver, m) -> reading``)."""

    def __init__(self, inner, fault=None, at=0, fault_where=False):
        self.inner, self.fault, self.at, self.fault_where = inner, fault, at, fault_where
        self.reads = 0
        self.where_reads = 0  # reads before the first command
        self.sent = []  # (read count when sent, setpoint) of every command / track
        self.holds = []
        self.readings = []  # every healthy reading returned
        self.released = threading.Event()  # a blocking fault waits for this

    @property
    def n_joints(self):
        return self.inner.n_joints

    @property
    def qlim(self):
        return self.inner.qlim

    @property
    def robot(self):
        return self.inner.robot

    @property
    def dt(self):
        return self.inner.dt

    @property
    def exact_readings(self):  # an honest driver of an ideal arm (the echo rule's exemption)
        return getattr(self.inner, "exact_readings", False)

    def command(self, setpoint):
        self.sent.append((self.reads, np.array(setpoint, dtype=float)))
        self.inner.command(setpoint)

    def track(self, q_ref, qd_ref=None, qdd_ref=None):
        self.sent.append((self.reads, np.array(q_ref, dtype=float)))
        self.inner.track(q_ref, qd_ref, qdd_ref)

    def hold(self, setpoint):
        self.holds.append(np.array(setpoint, dtype=float))
        self.inner.hold(setpoint)

    def read(self, timeout=None):
        m = self.inner.read(timeout)
        if not self.sent:  # where the arm is, before anything was sent
            self.where_reads += 1
            self.where_q = np.array(m.q, dtype=float)
            return self.fault(self, m) if self.fault_where else m
        r = self.reads
        self.reads += 1
        if self.fault is None or r < self.at:
            self.last_good = np.array(m.q, dtype=float)
            self.readings.append(m)
            return m
        return self.fault(self, m)

    def sent_after_fault(self):
        """Commands sent after the first faulty reading was returned."""
        return sum(1 for r, _ in self.sent if r > self.at)


class Replay:
    """A perfect model of a closed cycle of states: the successor of the newest state."""

    def __init__(self, cycle, memory=2):
        self.cycle = np.asarray(cycle, dtype=float)
        self.memory = memory
        self.n_dims_ = self.cycle.shape[1]

    def start(self):
        return self.cycle[np.arange(-self.memory + 1, 1) % len(self.cycle)]

    def predict_next(self, history):
        k = int(np.argmin(np.linalg.norm(self.cycle - history[-1], axis=1)))
        return self.cycle[(k + 1) % len(self.cycle)]


class Playback:
    """A memory-1 model that plays its states in order and then holds the last one."""

    memory = 1

    def __init__(self, states):
        self.states, self.k = np.asarray(states, dtype=float), 0
        self.n_dims_ = self.states.shape[1]

    def predict_next(self, history):
        self.k += 1
        return self.states[min(self.k, len(self.states) - 1)]


# ---------------------------------------------------------------------------- faults
def frozen(driver, m):
    """A frozen encoder: the reading before the fault, with a fresh timestamp."""
    if not hasattr(driver, "frozen_q"):
        driver.frozen_q = driver.last_good.copy()
    return Measurement(driver.frozen_q.copy(), m.timestamp, None if m.qd is None else m.qd * 0)


def blocking(driver, m):
    """A read that ignores its timeout and blocks until the test releases it."""
    driver.released.wait(30.0)
    return m


def check_stop(log, path, driver, reason, step, after=0):
    """The fault table's assertions: reason and step, ``after`` commands sent after the fault
    (0 unless the fault can only show over time), the last safe setpoint held once, the log on
    disk says the same and holds the same steps."""
    assert log.stop_reason == reason, log.stop_message
    assert log.stop_step == step and log.n_steps == step
    assert driver.sent_after_fault() == after
    assert len(driver.holds) == 1
    assert np.array_equal(driver.holds[0], log.held_setpoint)
    if log.n_steps:
        safe = log.setpoints[-1]
    elif log.stop_message.startswith("at the start"):  # the start not reached: where it was
        safe = driver.where_q
    else:
        safe = driver.sent[0][1]
    assert np.allclose(log.held_setpoint, safe, rtol=0, atol=1e-12)
    disk = read_log(path)
    assert disk.stop_reason == reason and disk.stop_step == step
    assert np.array_equal(disk.setpoints, log.setpoints)
    assert np.array_equal(disk.measured, log.measured)
    assert not journal_path(path).exists()
