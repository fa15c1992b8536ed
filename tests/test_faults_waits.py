"""Fault class 2 of the second campaign: nothing waits forever.

A blocking read without a supervisor, a Dask scheduler that accepts and never answers, a FIFO
or ``/dev/zero`` given as a via-point file: each ends within its deadline, in one line.
"""

from __future__ import annotations

import os
import socket
import threading
import time

import pytest

from faults_helpers import assert_clean_error, run_cli
from robot_faults import FaultDriver, Replay, blocking
from vqtam.robot import KinematicPuma, Supervisor, get_eight, reproduce
from vqtam.robot.paths.via_points import read_via_points
from vqtam.robot.safety.supervisor import FEEDBACK_ONLY_TIMEOUT, MAX_TIMEOUT

EIGHT = get_eight("vertical_gerono")


def test_reproduce_without_a_supervisor_has_a_deadline_on_a_blocking_read(tmp_path):
    drv = FaultDriver(KinematicPuma(0.5, random_state=1), blocking, at=3)
    model = Replay(EIGHT.cycle)
    t0 = time.perf_counter()
    try:
        log = reproduce(model, drv, model.start(), 6, log_path=tmp_path / "log.csv")
    finally:
        drv.released.set()  # let the blocked worker thread end
    elapsed = time.perf_counter() - t0
    assert log.stop_reason == "feedback_timeout" and "watchdog" in log.stop_message
    assert elapsed < FEEDBACK_ONLY_TIMEOUT * 1.1 + 0.01 + 3.0
    assert len(drv.holds) == 1


@pytest.mark.parametrize("name", ["timeout", "command_timeout"])
@pytest.mark.parametrize("value", [1e10, 1e300, MAX_TIMEOUT * 1.0001])
def test_a_timeout_beyond_a_day_is_refused_with_the_valid_range(name, value):
    with pytest.raises(ValueError, match=rf"{name} must be a finite number in \(0, 86400\]"):
        Supervisor(**{name: value})
    assert Supervisor(**{name: MAX_TIMEOUT}) is not None  # the boundary itself holds


class SilentServer:
    """A TCP server on 127.0.0.1 that accepts connections and never answers; it stops by
    itself after ``seconds`` (and when the test ends)."""

    def __init__(self, seconds: float = 30.0) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.accepted: list[socket.socket] = []
        self.stop_at = time.monotonic() + seconds
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while time.monotonic() < self.stop_at and not self.done.is_set():
            try:
                conn, _ = self.sock.accept()
                self.accepted.append(conn)
            except OSError:
                pass
        for c in self.accepted:
            c.close()
        self.sock.close()

    def close(self) -> None:
        self.done.set()
        self.thread.join(5)


@pytest.fixture
def silent_server():
    server = SilentServer()
    yield server
    server.close()
    assert not server.thread.is_alive()


def test_a_dask_scheduler_that_never_answers_fails_within_five_seconds(silent_server):
    pytest.importorskip("distributed")
    import distributed  # noqa: F401  (imported before the clock starts)

    from vqtam.study.runner.sweep import CONNECT_TIMEOUT_S, check_scheduler

    address = f"tcp://127.0.0.1:{silent_server.port}"
    t0 = time.perf_counter()
    with pytest.raises(ConnectionError, match="no answer") as info:
        check_scheduler(address)
    elapsed = time.perf_counter() - t0
    assert silent_server.accepted, "the client never connected: the test tested nothing"
    assert elapsed < CONNECT_TIMEOUT_S + 1.0, elapsed
    assert address in str(info.value) and "\n" not in str(info.value)


def test_paper_on_a_silent_scheduler_is_one_line(silent_server, tmp_path):
    pytest.importorskip("distributed")
    rc, _, err, _ = run_cli(
        "paper",
        "--out",
        tmp_path / "rep",
        "--dask-scheduler",
        f"tcp://127.0.0.1:{silent_server.port}",
        "--no-progress",
    )
    assert_clean_error(rc, err, "--dask-scheduler", "no answer")
    assert not (tmp_path / "rep").exists()


def test_a_fifo_as_via_point_file_is_refused_at_once(tmp_path):
    fifo = tmp_path / "points.csv"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="FIFO"):
        read_via_points(fifo)
    assert time.perf_counter() - t0 < 2
    rc, _, err, _ = run_cli("teach", "--via", fifo, "-o", tmp_path / "t.csv")
    assert_clean_error(rc, err, fifo, "FIFO")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_as_via_point_file_is_refused_without_reading_it(device, tmp_path):
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    t0 = time.perf_counter()
    rc, _, err, peak = run_cli("teach", "--via", device, "-o", tmp_path / "t.csv")
    assert_clean_error(rc, err, device, "character device", peak=peak)
    assert time.perf_counter() - t0 < 5 and peak < 8 << 20


def test_a_via_point_file_is_read_up_to_its_bound_only(tmp_path, monkeypatch):
    from vqtam.robot import via_points

    big = tmp_path / "big.csv"
    big.write_text("x,y,z\n" + "0.4,0.0,0.4\n" * 2000)
    monkeypatch.setattr(via_points, "MAX_VIA_BYTES", 1000)
    with pytest.raises(ValueError, match=r"at most 1,000 are read"):
        read_via_points(big)
