"""Worker processes forked from the study's process after it has imported the study's stack.

joblib's loky workers start as fresh interpreters: each of ``vqtam paper``'s two imports the
stack again (numpy, scipy, numba, the robot toolbox: about 2-3 s of CPU each on the 2-core
test machine), a third of ``--quick``'s CPU. On a platform with ``fork`` (Linux),
:func:`forked_workers` instead forks ``n_jobs`` processes from this one once it has imported
what the trials import; they inherit the imports, and :func:`vqtam.study.runner.sweep.
run_trials` sends the trials *and* the report's figure round to them (one pool, reused).
Results are those of any other backend: a trial's randomness comes only from its seeds.

The fork must come before this process runs any of numba's ``parallel=True`` kernels: the
threading layer here is GNU OpenMP, and a forked child of a process that has started it
aborts at its first parallel region ("fork() called from a process already using GNU
OpenMP"). :func:`forked_workers` therefore declines (yields False; the loky workers are used)
when that layer is already started, when ``fork`` is not available, or for one job.
"""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

__all__ = ["can_fork", "forked_workers", "pool_for"]

_POOL: dict[str, Any] = {}  # "pool": the installed executor, "n": its number of workers


def _numba_threads_started() -> bool:
    """Whether numba's threading layer (OpenMP here) has started in this process."""
    try:
        from numba.np.ufunc import parallel
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return bool(getattr(parallel, "_is_initialized", True))  # unknown numba: assume started


def can_fork() -> bool:
    """Whether workers may be forked from this process now (see the module docstring)."""
    return "fork" in multiprocessing.get_all_start_methods() and not _numba_threads_started()


def pool_for(n_jobs: int) -> ProcessPoolExecutor | None:
    """The installed forked pool when it has ``n_jobs`` workers, else None."""
    if _POOL.get("n") == n_jobs:
        return _POOL["pool"]
    return None


@contextlib.contextmanager
def forked_workers(n_jobs: int) -> Iterator[bool]:
    """Within the block, :func:`~vqtam.study.runner.sweep.run_trials` with ``n_jobs`` local
    jobs runs on ``n_jobs`` processes forked from this one now.

    Parameters
    ----------
    n_jobs : int
        Worker processes (> 1; 1 or less yields False and installs nothing).

    Yields
    ------
    bool
        True when the workers were forked; False when they could not be (:func:`can_fork`),
        and ``run_trials`` uses joblib's workers as without this block.

    Notes
    -----
    The workers are all forked on entry (from the calling thread, before this process starts
    other threads of its own). On a normal exit they are stopped and waited for (reaped: their
    CPU time counts as this process's children's); on an error they are told to stop without
    waiting.
    """
    if n_jobs <= 1 or _POOL or not can_fork():
        yield False
        return
    pool = ProcessPoolExecutor(max_workers=n_jobs, mp_context=multiprocessing.get_context("fork"))
    try:
        pool.submit(int).result()  # with fork, the first submit starts every worker
    except Exception:
        pool.shutdown(wait=False, cancel_futures=True)
        yield False
        return
    _POOL.update(pool=pool, n=n_jobs)
    try:
        yield True
    except BaseException:
        _POOL.clear()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    # Every result is back: the workers exit at once. Waiting for them (milliseconds) reaps
    # them, so that their CPU time is this process's children's (getrusage) and no worker
    # outlives the run.
    _POOL.clear()
    pool.shutdown(wait=True)
