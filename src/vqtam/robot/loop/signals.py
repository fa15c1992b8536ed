"""SIGTERM and SIGHUP stop a run like Ctrl-C: hold the arm, write the log, then leave.

A process manager ends a program with SIGTERM (systemd, docker stop, a batch scheduler) and a
closed terminal sends SIGHUP; their default action ends Python at once, with no ``finally``,
so the arm would be left on its last command and the log unwritten. :func:`stop_on_signals`
turns them, for the duration of a run, into :class:`StopSignal` (a ``KeyboardInterrupt``),
which the loop already answers with a hold and the log (:func:`vqtam.robot.loop.end.
finish_run`); the exception is raised again once the log is safe, and the CLI exits with
128 + the signal number, as a shell reports a signal.

Only signals whose handler is the default are taken (a program that installed its own keeps
it, and a signal ignored, as SIGHUP under ``nohup``, stays ignored), only in the main thread
(where Python delivers signals), and a second signal during the hold and the write is ignored
so that it cannot cut the log in half. SIGKILL cannot be caught: nothing can hold the arm then
(a real cell's drive needs its own watchdog).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["STOP_SIGNALS", "StopSignal", "signals_deferred", "stop_on_signals"]

#: The signals a run answers with a stop (those of them this platform has).
STOP_SIGNALS: tuple[int, ...] = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)
)


class StopSignal(KeyboardInterrupt):
    """A stop signal received during a run: ``signum`` and its ``name`` ("SIGTERM")."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        self.name = signal.Signals(signum).name
        super().__init__(self.name)


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Raise :class:`StopSignal` on the first SIGTERM/SIGHUP inside the block; ignore later ones.

    The previous handlers are restored on leaving. Outside the main thread, or for a signal
    with a handler of its own, nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum, frame):  # the signal module's signature
        if fired:
            return  # already stopping: let the hold and the log finish
        fired.append(signum)
        raise StopSignal(signum)

    previous = {}
    for sig in STOP_SIGNALS:
        if signal.getsignal(sig) is signal.SIG_DFL:
            previous[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGTERM/SIGHUP back inside the block (the hold and the write of the log).

    A signal that arrives meanwhile is delivered on leaving (``pthread_sigmask``, where the
    platform has it; elsewhere nothing is deferred).
    """
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = mask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)
