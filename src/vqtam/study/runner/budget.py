"""Where the study's time goes: each experiment's wall and CPU seconds, and numba's compiling.

A trial runs several experiments one after the other (:func:`vqtam.study.experiments.paper.
kinematic_unit`: E1/E2, E3, E4/E5, E6, E7); :class:`Laps` is a lap clock that the trial
stops at the end of each experiment. It measures the calling thread's CPU time
(``time.thread_time``: the trials run numba on one thread, :func:`~vqtam.study.runner.protocol.
single_threaded_numba`, so a worker's trial is its thread's work) and the wall time, and
books the CPU seconds numba spends compiling kernels during a lap (first calls, read from
numba's ``numba:compile`` events) under ``"numba compilation"`` instead of the experiment.
The records go into the study's ``budget`` table (one per trial and experiment, wall-clock
fields: not reproducible) and the report sums them (:func:`summarize`).

>>> laps = Laps()
>>> _ = sum(range(1000)); laps.lap("E2")
>>> [r["experiment"] for r in laps.records({"trial": "x"})]
['E2']
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Callable
from typing import Any

__all__ = ["COMPILATION", "Laps", "summarize", "timed"]

#: The row under which the CPU seconds spent compiling numba kernels are booked.
COMPILATION = "numba compilation"

_compile = threading.local()  # per thread: CPU seconds compiling, and the open compilations
_listening = False


def _install_listener() -> None:
    """Count numba's compile time per thread (once per process; exclusive of nested ones)."""
    global _listening
    if _listening:
        return
    try:
        from numba.core import event
    except ImportError:  # pragma: no cover - numba is a core dependency
        return

    class _Listener(event.Listener):
        def on_start(self, ev):
            stack = getattr(_compile, "stack", None)
            if stack is None:
                stack = _compile.stack = []
            stack.append((time.thread_time(), time.perf_counter()))

        def on_end(self, ev):
            stack = getattr(_compile, "stack", [])
            if not stack:
                return
            c0, w0 = stack.pop()
            if not stack:  # only the outermost compilation counts (nested ones are in it)
                cpu, wall = getattr(_compile, "total", (0.0, 0.0))
                now = (cpu + time.thread_time() - c0, wall + time.perf_counter() - w0)
                _compile.total = now

    event.register("numba:compile", _Listener())
    _listening = True


def _compiled_s() -> tuple[float, float]:
    """(CPU, wall) seconds this thread has spent compiling numba kernels so far."""
    return getattr(_compile, "total", (0.0, 0.0))


class Laps:
    """A lap clock: :meth:`lap` books the time since the last lap (or the start) to a name.

    Wall time by ``time.perf_counter``, CPU time by ``time.thread_time`` (seconds); numba's
    compile time within a lap goes to :data:`COMPILATION`.
    """

    def __init__(self) -> None:
        _install_listener()
        self._laps: dict[str, list[float]] = {}
        self._t = (time.perf_counter(), time.thread_time(), *_compiled_s())

    def lap(self, name: str) -> None:
        """Book the time since the previous lap to ``name`` (added if it is booked again)."""
        now = (time.perf_counter(), time.thread_time(), *_compiled_s())
        wall, cpu, comp_cpu, comp_wall = (b - a for a, b in zip(self._t, now, strict=True))
        for key, w, c in (
            (name, wall - comp_wall, cpu - comp_cpu),
            (COMPILATION, comp_wall, comp_cpu),
        ):
            if key == COMPILATION and comp_cpu <= 0.0:
                continue
            acc = self._laps.setdefault(key, [0.0, 0.0])
            acc[0] += max(w, 0.0)
            acc[1] += max(c, 0.0)
        self._t = now

    def records(self, base: dict[str, Any]) -> list[dict[str, Any]]:
        """One record per booked name: ``{**base, "experiment", "wall_s", "cpu_s"}``."""
        return [
            {**base, "experiment": k, "wall_s": float(w), "cpu_s": float(c)}
            for k, (w, c) in self._laps.items()
        ]


def _timed_call(experiment: str, fn: Callable, /, **kwargs: Any) -> dict[str, Any]:
    laps = Laps()
    out = dict(fn(**kwargs))
    laps.lap(experiment)
    out["budget"] = laps.records({"trial": experiment})
    return out


def timed(experiment: str, fn: Callable) -> Callable:
    """``fn`` (a trial returning a dict of tables) that also returns its ``budget`` records,
    the whole trial booked to ``experiment`` (picklable: a partial of a module function)."""
    return functools.partial(_timed_call, experiment, fn)


def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per experiment: summed wall and CPU seconds of the trials and their shares (%).

    Parameters
    ----------
    records : list of dict
        The ``budget`` table.

    Returns
    -------
    list of dict
        ``experiment``, ``cpu_s``, ``cpu_share_pct``, ``wall_s`` (summed over the trials,
        which run in parallel), ``wall_share_pct``, ``trials``; in first-seen order, with
        :data:`COMPILATION` last.
    """
    order: dict[str, list[float]] = {}
    for r in records:
        acc = order.setdefault(r["experiment"], [0.0, 0.0, 0])
        acc[0] += r["wall_s"]
        acc[1] += r["cpu_s"]
        acc[2] += 1
    names = [n for n in order if n != COMPILATION] + [n for n in order if n == COMPILATION]
    wall = sum(v[0] for v in order.values()) or 1.0
    cpu = sum(v[1] for v in order.values()) or 1.0
    return [
        {
            "experiment": n,
            "cpu_s": order[n][1],
            "cpu_share_pct": 100.0 * order[n][1] / cpu,
            "wall_s": order[n][0],
            "wall_share_pct": 100.0 * order[n][0] / wall,
            "trials": order[n][2],
        }
        for n in names
    ]
