"""Forked study workers: same results in task order, reuse, refusal after OpenMP, clean end."""

import os
import time

import pytest

from vqtam.study.runner import forked
from vqtam.study.runner.sweep import Task, run_trials

pytestmark = pytest.mark.skipif(
    "fork" not in __import__("multiprocessing").get_all_start_methods(), reason="no fork"
)


def _slow_square(x, delay):
    time.sleep(delay)
    return x * x


def _pid():
    return os.getpid()


def _tasks():
    # the first tasks are the slowest, so they finish last
    return [Task(_slow_square, {"x": k, "delay": 0.2 if k < 2 else 0.0}) for k in range(6)]


@pytest.fixture
def forkable(monkeypatch):
    # the tasks here run no numba kernel, so a started OpenMP layer in pytest cannot matter
    monkeypatch.setattr(forked, "_numba_threads_started", lambda: False)


def test_forked_workers_keep_the_task_order_and_are_reused(forkable):
    ticks = []
    with forked.forked_workers(2) as ok:
        assert ok and forked.pool_for(2) is not None and forked.pool_for(3) is None
        out = run_trials(_tasks(), n_jobs=2, progress=ticks.append)
        pids = set(run_trials([Task(_pid) for _ in range(8)], n_jobs=2))
        again = set(run_trials([Task(_pid) for _ in range(8)], n_jobs=2))
    assert out == [0, 1, 4, 9, 16, 25] and ticks == [1] * 6
    assert os.getpid() not in pids
    assert len(pids | again) <= 2  # the same two processes both rounds: no new workers
    assert forked.pool_for(2) is None  # uninstalled on exit


def test_a_trial_error_reaches_the_caller(forkable):
    with forked.forked_workers(2), pytest.raises(TypeError):
        run_trials(
            [
                Task(_slow_square, {"x": 1, "delay": 0.0}),
                Task(_slow_square, {"x": 1, "delay": "no"}),
            ],
            n_jobs=2,
        )


def test_declines_after_openmp_started_and_for_one_job(monkeypatch):
    monkeypatch.setattr(forked, "_numba_threads_started", lambda: True)
    with forked.forked_workers(2) as ok:
        assert not ok and forked.pool_for(2) is None
        assert run_trials(_tasks(), n_jobs=2) == [0, 1, 4, 9, 16, 25]  # joblib's workers
    monkeypatch.setattr(forked, "_numba_threads_started", lambda: False)
    with forked.forked_workers(1) as ok:
        assert not ok


def test_openmp_detection_follows_numba():
    from numba.np.ufunc import parallel

    assert forked._numba_threads_started() is bool(parallel._is_initialized)


def _parser_with(end_at_once):
    import argparse

    p = argparse.ArgumentParser()
    p.set_defaults(verb="fake", func=lambda args: setattr(args, "end_at_once", end_at_once) or 3)
    return p


@pytest.mark.parametrize("end_at_once", [True, False])
def test_the_console_command_ends_at_once_only_when_the_verb_says_so(monkeypatch, end_at_once):
    import vqtam.cli as cli

    ended = []
    monkeypatch.setattr(cli, "build_parser", lambda: _parser_with(end_at_once))
    monkeypatch.setattr(cli.os, "_exit", ended.append)
    monkeypatch.setattr("sys.argv", ["vqtam"])
    assert cli.main() == 3  # os._exit is stubbed: main goes on and returns
    assert ended == ([3] if end_at_once else [])
    ended.clear()
    assert cli.main([]) == 3 and ended == []  # a caller of main([...]) gets the status back
