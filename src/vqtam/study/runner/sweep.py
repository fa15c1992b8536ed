"""Running a sweep of independent trials: serially, with joblib on this machine, or on a Dask
cluster, always with the same results for the same seeds.

Every trial is a plain function call ``fn(**kwargs)`` whose randomness comes only from seeds in
its arguments, so the order or the place in which trials run cannot change what they return.
:func:`run_trials` keeps the order of the task list in its output, whatever order the trials
finish in (the progress callback is called as each one finishes).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..._workers import run_in_worker
from .forked import pool_for

__all__ = ["Task", "check_scheduler", "run_trials"]

#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class Task:
    """One trial: ``fn(**kwargs)``; ``label`` names it in progress output."""

    fn: Callable[..., Any]
    kwargs: dict = field(default_factory=dict)
    label: str = ""

    def __call__(self) -> Any:
        return self.fn(**self.kwargs)


def _call(index: int, task: Task) -> tuple[int, Any]:
    return index, task()


def _call_in_worker(parent_pid: int, index: int, task: Task) -> tuple[int, Any]:
    return run_in_worker(parent_pid, _call, index, task)


def _within_deadline(fn: Callable[[], Any], address: str, what: str) -> Any:
    """``fn()`` on a daemon thread, given up after :data:`CONNECT_TIMEOUT_S` (ConnectionError).

    ``distributed`` bounds the TCP connect by its ``timeout`` but not the handshake after it:
    an address that accepts and never answers kept ``Client`` waiting for minutes.
    """
    import threading

    box: dict[str, Any] = {}

    def attempt() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=attempt, daemon=True, name="vqtam-dask-connect")
    worker.start()
    worker.join(CONNECT_TIMEOUT_S)
    if worker.is_alive():
        raise ConnectionError(
            f"no answer from the Dask scheduler at {address!r} within {CONNECT_TIMEOUT_S:g} s "
            f"({what}: something accepts connections there but does not answer as a scheduler)"
        )
    if "error" in box:
        raise box["error"]
    return box["value"]


def _connect(address: str):
    """A ``distributed.Client`` on ``address``, or ConnectionError naming it, within
    :data:`CONNECT_TIMEOUT_S` seconds however the far end behaves."""
    from distributed import Client

    if not isinstance(address, str) or not address.strip():
        raise ValueError(
            f"dask_scheduler must be an address such as tcp://host:8786, got {address!r}"
        )
    try:
        return _within_deadline(
            # distributed's own refusal (a closed port) comes inside the deadline
            lambda: Client(address, timeout=f"{0.8 * CONNECT_TIMEOUT_S}s"),
            address,
            "connecting",
        )
    except ValueError as exc:
        raise ConnectionError(
            f"{address!r} is not a Dask scheduler address such as tcp://host:8786 ({exc})"
        ) from None
    except (OSError, TimeoutError) as exc:
        if isinstance(exc, ConnectionError) and str(exc).startswith("no answer"):
            raise
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ConnectionError(
            f"cannot reach the Dask scheduler at {address!r} within {CONNECT_TIMEOUT_S:g} s "
            f"({reason})"
        ) from None


def check_scheduler(address: str) -> int:
    """Connect to a Dask scheduler and return its number of workers (checks it before work).

    Raises
    ------
    ConnectionError
        The scheduler cannot be reached.
    """
    client = _connect(address)
    try:
        info = _within_deadline(client.scheduler_info, address, "asking for its workers")
        return len(info.get("workers", {}))
    finally:
        with contextlib.suppress(Exception):
            _within_deadline(client.close, address, "closing")


@contextlib.contextmanager
def _dask_backend(address: str) -> Iterator[None]:
    import joblib

    client = _connect(address)
    try:
        with joblib.parallel_config(backend="dask"):
            yield
    finally:
        client.close()


def run_trials(
    tasks: Sequence[Task],
    *,
    n_jobs: int = 1,
    dask_scheduler: str | None = None,
    progress: Callable[[int], None] | None = None,
    batch_size: int | str = 1,
) -> list[Any]:
    """Run every task and return the results in task order.

    Parameters
    ----------
    tasks : sequence of Task
    n_jobs : int, default=1
        1 runs serially in this process (no pickling); more uses that many joblib (loky)
        worker processes, or the processes forked by :func:`~vqtam.study.runner.forked.
        forked_workers` when that block has forked as many; -1 every core.
        Ignored with ``dask_scheduler``.
    dask_scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``); the tasks then run on
        its workers through joblib's Dask backend.
    progress : callable, optional
        Called with 1 each time a task finishes.
    batch_size : int or "auto", default=1
        joblib batch size (tasks are meant to be coarse: one is tens of milliseconds or more).

    Raises
    ------
    ConnectionError
        The Dask scheduler cannot be reached.
    """
    if not tasks:
        return []
    if dask_scheduler is None and n_jobs == 1:
        out = []
        for task in tasks:
            out.append(task())
            if progress:
                progress(1)
        return out
    me = os.getpid()
    pool = None if dask_scheduler else pool_for(n_jobs)
    if pool is not None:  # forked workers (vqtam.study.runner.forked)
        from concurrent.futures import as_completed

        futures = [pool.submit(_call_in_worker, me, i, t) for i, t in enumerate(tasks)]
        results: dict[int, Any] = {}
        try:
            for future in as_completed(futures):
                index, result = future.result()
                results[index] = result
                if progress:
                    progress(1)
        finally:
            for future in futures:
                future.cancel()
        return [results[i] for i in range(len(tasks))]
    from joblib import Parallel, delayed

    ctx = _dask_backend(dask_scheduler) if dask_scheduler else contextlib.nullcontext()
    results = {}
    with ctx:
        parallel = Parallel(
            n_jobs=-1 if dask_scheduler else n_jobs,
            return_as="generator_unordered",
            batch_size=batch_size,
        )
        jobs = (delayed(_call_in_worker)(me, i, t) for i, t in enumerate(tasks))
        for index, result in parallel(jobs):
            results[index] = result
            if progress:
                progress(1)
    return [results[i] for i in range(len(tasks))]
