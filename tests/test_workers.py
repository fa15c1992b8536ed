"""Workers end with their parent: a study killed with SIGKILL leaves no processes behind.

The attack: a process runs trials on two joblib (loky) workers that sleep, and is killed with
SIGKILL while they run. Through :func:`vqtam._workers.run_in_worker` (core) and
:func:`vqtam.study.runner.sweep.run_trials` (the study extra) the workers are gone within seconds; through a plain ``joblib.Parallel`` (the control, the case built to fail) they
outlive their parent, which shows the check can see an orphan.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from vqtam._workers import exit_with_parent, run_in_worker

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX process groups")

_SCRIPT = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path

    def nap(folder):
        Path(folder, f"{os.getpid()}.pid").write_text("")
        time.sleep(60)

    if __name__ == "__main__":
        folder, how = sys.argv[1], sys.argv[2]
        if how == "run_trials":
            from vqtam.study.runner.sweep import Task, run_trials
            run_trials([Task(nap, {"folder": folder}) for _ in range(2)], n_jobs=2)
        elif how == "forked":
            from vqtam.study.runner.forked import forked_workers
            from vqtam.study.runner.sweep import Task, run_trials
            with forked_workers(2) as ok:
                assert ok
                run_trials([Task(nap, {"folder": folder}) for _ in range(2)], n_jobs=2)
        elif how == "run_in_worker":
            from joblib import Parallel, delayed
            from vqtam._workers import run_in_worker
            me = os.getpid()
            Parallel(n_jobs=2)(delayed(run_in_worker)(me, nap, folder) for _ in range(2))
        else:
            from joblib import Parallel, delayed
            Parallel(n_jobs=2)(delayed(nap)(folder) for _ in range(2))
    """
)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead; only its parent (init here) has not reaped it yet
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().rsplit(")", 1)[1].split()[0] == "Z")


def _workers_after_kill(tmp_path: Path, how: str, wait_s: float) -> list[int]:
    """Start the script, SIGKILL it once both workers run, return the pids still alive."""
    script = tmp_path / "study.py"
    script.write_text(_SCRIPT)
    folder = tmp_path / how
    folder.mkdir()
    proc = subprocess.Popen([sys.executable, str(script), str(folder), how])
    try:
        deadline = time.monotonic() + 60
        while len(list(folder.glob("*.pid"))) < 2:
            assert proc.poll() is None, "the script ended before its workers started"
            assert time.monotonic() < deadline, "the workers did not start within 60 s"
            time.sleep(0.05)
        pids = [int(p.stem) for p in folder.glob("*.pid")]
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


def _has_study_extra() -> bool:
    try:
        import vqtam.study.runner.sweep  # noqa: F401
    except ImportError:  # MissingExtra: the floors run has the core only
        return False
    return True


@pytest.mark.slow
def test_killed_workers_through_run_in_worker_end(tmp_path):
    assert _workers_after_kill(tmp_path, "run_in_worker", wait_s=10.0) == []


@pytest.mark.slow
@pytest.mark.skipif(not _has_study_extra(), reason="needs the 'study' extra")
def test_a_killed_study_leaves_no_workers(tmp_path):
    assert _workers_after_kill(tmp_path, "run_trials", wait_s=10.0) == []


@pytest.mark.skipif(not _has_study_extra(), reason="needs the 'study' extra")
def test_a_killed_study_leaves_no_forked_workers(tmp_path):
    assert _workers_after_kill(tmp_path, "forked", wait_s=10.0) == []


@pytest.mark.slow
def test_plain_joblib_workers_outlive_a_killed_parent(tmp_path):
    left = _workers_after_kill(tmp_path, "joblib", wait_s=3.0)
    try:
        assert len(left) == 2  # the control: without the watch the orphans stay
    finally:
        for pid in left:
            os.kill(pid, signal.SIGKILL)


def test_the_dispatcher_and_strangers_are_not_watched():
    assert exit_with_parent(os.getpid()) is False  # the dispatching process itself
    assert exit_with_parent(os.getppid() + 10**6) is False  # not this process's parent
    assert run_in_worker(os.getpid(), sum, [1, 2, 3]) == 6
