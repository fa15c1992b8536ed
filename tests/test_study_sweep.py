"""The sweep runner: task order, progress, joblib and Dask backends, unreachable schedulers."""

import time

import pytest

from vqtam.study import sweep
from vqtam.study.runner.sweep import Task, check_scheduler, run_trials


def _slow_square(x, delay):
    time.sleep(delay)
    return x * x


def _tasks():
    # the first tasks are the slowest, so they finish last in a parallel run
    return [Task(_slow_square, {"x": k, "delay": 0.2 if k < 2 else 0.0}) for k in range(6)]


def test_serial_in_task_order_with_progress():
    ticks = []
    assert run_trials(_tasks(), progress=ticks.append) == [0, 1, 4, 9, 16, 25]
    assert ticks == [1] * 6
    assert run_trials([]) == []


def test_joblib_keeps_the_task_order():
    ticks = []
    out = run_trials(_tasks(), n_jobs=2, progress=ticks.append)
    assert out == [0, 1, 4, 9, 16, 25] and len(ticks) == 6


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    # in-process threads: starting process workers would cost seconds
    with distributed.LocalCluster(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as c:
        yield c


def test_dask_backend_keeps_the_task_order(cluster):
    ticks = []
    out = run_trials(_tasks(), dask_scheduler=cluster.scheduler_address, progress=ticks.append)
    assert out == [0, 1, 4, 9, 16, 25] and len(ticks) == 6
    assert check_scheduler(cluster.scheduler_address) == 1


def test_an_unreachable_scheduler_is_a_connection_error(monkeypatch):
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT_S", 0.5)
    with pytest.raises(
        ConnectionError, match=r"cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"
    ):
        run_trials(_tasks(), dask_scheduler="tcp://127.0.0.1:9")
    with pytest.raises(ConnectionError, match="not a Dask scheduler address"):
        check_scheduler("no-port-here")
    with pytest.raises(ValueError, match="dask_scheduler must be an address"):
        check_scheduler("  ")
