"""The crash journal of a running reproduction: every complete step, appended and flushed.

While a reproduction runs with a ``log_path``, every complete step is appended and flushed to
``<log_path>.journal.csv`` (the CSV log format of :mod:`vqtam.robot.files.logfile`, ``stop_reason``
``"incomplete"``, ``stop_step`` -1); when the run ends the log is written and the journal
removed. After a crash the journal holds every step that completed; :func:`read_log` reads it.

One live run per log. The journal is created exclusively (:func:`vqtam.io.safe.create_exclusive`:
``O_CREAT | O_EXCL | O_NOFOLLOW``, under a temporary name, locked with ``flock``, then linked
into place), and holds its lock while the run lives. A second run with the same log finds the
lock taken and refuses in one line (:class:`JournalBusy`), leaving the live journal alone. A
journal whose lock is free is a dead run's (the lock dies with its process, however it was
killed): it is replaced, as the run that left it can no longer finish it. A symbolic link, a
FIFO or anything but a regular file at the journal's path is refused, never followed or
waited on. Closing removes the journal only if it is still this run's file (same inode).
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ...io.safe import open_existing
from .logfile import _columns, _header, _row, _to_json

__all__ = ["JournalBusy", "LogJournal", "journal_path"]


class JournalBusy(ValueError):
    """Another live run writes the same log (its journal is locked)."""


def journal_path(log_path) -> Path:
    """Where a run with ``log_path`` keeps its journal: ``<log_path>.journal.csv``."""
    log_path = Path(log_path)
    return log_path.with_name(log_path.name + ".journal.csv")


class LogJournal:
    """Append-only CSV of the steps of a running reproduction, flushed at every step.

    Opening it checks at once that the log's folder is writable, before the robot moves;
    :meth:`start` writes the header, :meth:`append` one step, :meth:`close` ends it.

    Parameters
    ----------
    path : path-like
        The journal file (see :func:`journal_path`); created or truncated.
    n_joints : int
    meta : dict
    """

    def __init__(self, path, n_joints: int, meta: dict[str, Any]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.n_joints = n_joints
        self.meta = meta
        fd = _claim(self.path)
        self._stat = os.fstat(fd)
        self._fh = os.fdopen(fd, "w", encoding="utf-8", newline="")
        self._writer = csv.writer(self._fh, lineterminator="\n")
        self._nan3 = [math.nan] * 3

    def start(self, initial_history: np.ndarray) -> None:
        """Write the header: format, units, the initial history, the columns."""
        nan = np.full(self.n_joints, np.nan)
        head = {
            "stop_reason": "incomplete",
            "stop_message": "journal of a run that has not finished (or crashed)",
            "stop_step": -1,
            "writer_pid": os.getpid(),
            "n_joints": self.n_joints,
            "initial_history": _to_json(initial_history),
            "held_setpoint": _to_json(nan),
            "rejected_setpoint": _to_json(nan),
            "rejected_measurement": _to_json(nan),
            "meta": self.meta,
        }
        self._fh.write(_header(head))
        self._writer.writerow(_columns(self.n_joints, self.meta))
        self._fh.flush()

    def append(
        self,
        k: int,
        timestamp: float,
        times: tuple[float, float, float, float],
        setpoint: np.ndarray,
        measured: np.ndarray,
    ) -> None:
        """Write step ``k`` and flush it to the operating system."""
        self._writer.writerow(
            _row(k, [timestamp, *times, *setpoint.tolist(), *measured.tolist(), *self._nan3])
        )
        self._fh.flush()

    def close(self, remove: bool = True) -> None:
        """Close; remove the file when the final log has been written (only if the path is
        still this run's journal: removed while the lock is held)."""
        if self._fh.closed:
            return
        with contextlib.suppress(OSError):
            os.fsync(self._fh.fileno())
        if remove:
            with contextlib.suppress(OSError):
                if os.path.samestat(os.stat(self.path, follow_symlinks=False), self._stat):
                    self.path.unlink()
        self._fh.close()


def _writer_pid(fd: int) -> str:
    """`` (pid N)`` from the header of a live journal, or ``""``."""
    with contextlib.suppress(OSError, ValueError):
        head = os.pread(fd, 4096, 0).decode("utf-8", "replace")
        m = re.search(r"^# writer_pid: (\d+)$", head, re.M)
        if m:
            return f" (pid {m.group(1)})"
    return ""


def _claim(path: Path) -> int:
    """A new, locked journal at ``path``; its descriptor (see the module docstring).

    Raises
    ------
    JournalBusy
        A live run holds the journal.
    ValueError
        Something other than a regular file is at ``path``.
    """
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent
    )
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # nobody else knows the file yet
        for _ in range(3):
            try:
                os.link(tmp, path)  # never follows or replaces what is at ``path``
                return fd
            except FileExistsError:
                pass
            old = open_existing(path, "the journal")
            try:
                try:
                    fcntl.flock(old, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    log = path.name.removesuffix(".journal.csv")
                    raise JournalBusy(
                        f"another run{_writer_pid(old)} is writing the log {path.parent / log} "
                        f"now (its journal {path} is locked); wait for it to end or give "
                        "another log path"
                    ) from None
                # a dead run's journal: replace it, if it is still the one at ``path``
                with contextlib.suppress(FileNotFoundError):
                    if os.path.samestat(os.stat(path, follow_symlinks=False), os.fstat(old)):
                        os.unlink(path)
            finally:
                os.close(old)
        raise JournalBusy(f"the journal {path} keeps being taken by other runs; try again")
    except BaseException:
        os.close(fd)
        raise
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


def _umask() -> int:
    from ...io import current_umask

    return current_umask()
