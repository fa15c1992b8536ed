"""Row-parallel calls of ``nogil`` kernels on a small thread pool.

The kernels that split work over rows (batch winner search, winners of many inputs) run
serially on a range of rows and release the GIL; this module calls them on contiguous parts
of the rows from plain Python threads, the caller's thread taking the first part. Not numba's
``parallel=True``: with its default OpenMP layer a parallel region took 1.6-7.6 ms on this
2-core machine whenever another process held a core (spinning threads wait for a descheduled
one), against 0.02-0.08 ms for this pool; ``prange`` kernels also compile several times slower.

The number of threads is ``numba.config.NUMBA_NUM_THREADS`` (the ``NUMBA_NUM_THREADS``
environment variable, default: the number of CPUs).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba

__all__ = ["n_workers", "one_blas_thread", "run_parts", "run_rows", "split_rows"]

_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_lock = threading.Lock()


def _forget_pool_after_fork() -> None:
    # A forked child inherits the pool object but not its threads: submitting to it would wait
    # forever. Start afresh (and with a fresh lock, which the fork may have caught held).
    global _pool, _pool_size, _lock
    _pool, _pool_size, _lock = None, 0, threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool_after_fork)


_blas = None


def one_blas_thread():
    """A context manager that limits BLAS to one thread: NumPy's (``@`` in the batch update)
    and SciPy's (numba's ``np.dot`` in the compiled kernels calls
    ``scipy.linalg.cython_blas``).

    The kernels here run one block loop per thread and call ``np.dot`` on small tiles; BLAS
    threads woken by those products would spin and take the cores from them. A
    ``threadpoolctl.ThreadpoolController`` is made once, at the first call, after both
    libraries are loaded (SciPy's is imported here first): ``threadpool_limits`` scans every
    loaded library at each entry, 1-5 ms measured here (about 1 % of a batch fit of 100,000
    samples), against 0.03 ms for the kept controller.
    """
    global _blas
    if _blas is None:
        import scipy.linalg.cython_blas  # noqa: F401  (loads the BLAS numba's np.dot calls)
        from threadpoolctl import ThreadpoolController

        _blas = ThreadpoolController()
    return _blas.limit(limits=1, user_api="blas")


def n_workers() -> int:
    """Threads used for row-parallel kernels (numba's configured thread count)."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS))


def _get_pool(size: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size < size:
            _pool = ThreadPoolExecutor(max_workers=size, thread_name_prefix="vqtam")
            _pool_size = size
        return _pool


def split_rows(n_rows: int, min_rows: int = 2048) -> list[int]:
    """Bounds of the contiguous parts of ``range(n_rows)``, one per thread worth starting.

    Parameters
    ----------
    n_rows : int
    min_rows : int
        Fewest rows worth a thread of their own.

    Returns
    -------
    list of int
        ``[0, b_1, ..., n_rows]``: part i is ``range(bounds[i], bounds[i + 1])``.
    """
    k = min(n_workers(), max(1, n_rows // max(min_rows, 1)))
    return [n_rows * i // k for i in range(k + 1)]


def run_parts(kernel: Callable[..., Any], bounds: list[int], *args: Any) -> list[Any]:
    """Call ``kernel(*args, i, lo, hi)`` for each part i of ``bounds``; their results.

    The calling thread runs part 0, the pool the others. Kernels that write a result per part
    (e.g. partial sums) index it by ``i``.
    """
    k = len(bounds) - 1
    if k <= 1:
        return [kernel(*args, 0, bounds[0], bounds[-1])]
    pool = _get_pool(k - 1)
    futures = [pool.submit(kernel, *args, i, bounds[i], bounds[i + 1]) for i in range(1, k)]
    first = kernel(*args, 0, bounds[0], bounds[1])
    return [first, *(f.result() for f in futures)]


def _drop_part(kernel: Callable[..., Any]) -> Callable[..., Any]:
    def call(*args: Any) -> Any:
        return kernel(*args[:-3], *args[-2:])

    return call


def run_rows(
    kernel: Callable[..., Any], n_rows: int, *args: Any, min_rows: int = 2048
) -> list[Any]:
    """Call ``kernel(*args, lo, hi)`` on contiguous parts of ``range(n_rows)``; their results.

    Parameters
    ----------
    kernel : callable
        A compiled ``nogil`` function whose last two arguments are the row range.
    n_rows : int
    *args
        Leading arguments of ``kernel``.
    min_rows : int
        Fewest rows worth a thread of their own; smaller inputs run in the calling thread.

    Returns
    -------
    list
        ``kernel``'s return value for each part, in row order.
    """
    bounds = split_rows(n_rows, min_rows)
    if len(bounds) <= 2:  # one part: call directly, no wrapper
        return [kernel(*args, 0, n_rows)]
    return run_parts(_drop_part(kernel), bounds, *args)
