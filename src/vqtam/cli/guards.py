"""Checks every verb shares, run by :func:`vqtam.cli.main` before the verb does any work.

- **Extras.** A verb that needs an optional extra (:mod:`vqtam._extras`) says so in one line
  with the exact ``pip install 'vqtam[...]'`` command.
- **Output paths.** An output (``-o``, ``--states``, ``--gif``) that is one of the verb's
  inputs (same device and inode: also through a symbolic or hard link), that is not a regular
  file (a device, a FIFO, a folder), or that two outputs share, is refused.
- **Resources.** The memory that the sizes asked for need (neurons, iterations, steps, the
  dynamic plant's settle time) is estimated and compared with the memory available; what
  cannot fit is refused in one line instead of ending in a MemoryError.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from .._extras import extra_of, require
from .._validation import available_memory
from ..io import check_output_path
from .errors import CLIError

__all__ = ["VERB_EXTRAS", "available_memory", "check_args", "check_memory", "check_ticks"]

#: verb -> the extra it needs.
VERB_EXTRAS = {
    "teach": "robot",
    "reproduce": "robot",
    "plot": "robot",
    "robot-xml": "robot",
    "paper": "study",
    "bench-lfd": "lfd",
}
#: attribute of the parsed arguments -> the option that names an output file.
OUTPUT_OPTIONS = {
    "output": "-o/--output",
    "states": "--states",
    "gif": "--gif",
    "video": "--video",
}

# Bytes per unit of each request (measured orders of magnitude, rounded up).
_BYTES_PER_ITER = 48  # order, t, eta(t), sigma(t) of the schedule: six float64/int64 each
_BYTES_PER_STEP = {"rollout": 1_000, "reproduce": 2_000}  # arrays + the CSV text of a row
_BYTES_PER_SAMPLE = 400  # dynamic plant: the quintic's q, qd, qdd and the state per 1 ms
_BYTES_PER_TICK = 2_000  # dense reproduction: as a reproduce step (arrays + the CSV row)
_DT = 1e-3  # the dynamic plant's integration step, s


def _size(n: float) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} PB"  # pragma: no cover


def check_memory(n_bytes: float, request: str, why: str, hint: str) -> None:
    """Raise CLIError if ``n_bytes`` cannot fit in 80 % of the available memory."""
    avail = available_memory()
    if n_bytes > 0.8 * avail:
        raise CLIError(
            f"{request} needs about {_size(n_bytes)} of memory ({why}); about "
            f"{_size(avail)} is available: {hint}"
        )


def _check_resources(args: argparse.Namespace) -> None:
    n = getattr(args, "n_neurons", None)
    if isinstance(n, int):
        check_memory(
            8.0 * n * n + 64.0 * n,
            f"--n-neurons {n}",
            "the lattice's table of squared distances between neurons, n x n float64",
            "use fewer neurons",
        )
    n_iter = getattr(args, "n_iter", None)
    if isinstance(n_iter, int):
        check_memory(
            float(_BYTES_PER_ITER) * n_iter,
            f"--n-iter {n_iter}",
            "the schedule of eta(t), sigma(t) and the order of presentation",
            "use fewer iterations",
        )
    steps = getattr(args, "steps", None)
    if isinstance(steps, int) and args.verb in _BYTES_PER_STEP:
        check_memory(
            float(_BYTES_PER_STEP[args.verb]) * steps,
            f"--steps {steps}",
            "the states and the file written",
            "ask for fewer steps",
        )
    settle = getattr(args, "settle_time", None)
    if isinstance(settle, float) and getattr(args, "plant", None) in ("dynamic", "mujoco"):
        check_memory(
            _BYTES_PER_SAMPLE * settle / _DT,
            f"--settle-time {settle:g}",
            f"the {args.plant} plant integrates every setpoint at {1 / _DT:g} Hz",
            "use a settle time of a few seconds",
        )
    if getattr(args, "dense", None) is not None:
        duration = getattr(args, "duration", None)
        if isinstance(duration, float):
            check_ticks(duration, f"--duration {duration:g}")
        period = getattr(args, "via_period", None)
        if isinstance(period, float):
            check_memory(
                _BYTES_PER_SAMPLE * period / _DT,
                f"--via-period {period:g}",
                f"the reference between two via points is sampled at {1 / _DT:g} Hz",
                "use a via period of a few seconds",
            )


def check_ticks(duration: float, request: str, dt: float = _DT) -> None:
    """Refuse a dense run of ``duration`` simulated seconds whose log cannot fit in memory
    (:data:`_BYTES_PER_TICK` per control tick of ``dt``)."""
    check_memory(
        _BYTES_PER_TICK * duration / dt,
        request,
        f"{duration / dt:.3g} control ticks of {dt * 1e3:g} ms, each kept in the log",
        "ask for a shorter --duration",
    )


def _paths(value) -> list[Path]:
    if isinstance(value, Path):
        return [value]
    if isinstance(value, list | tuple):
        return [v for v in value if isinstance(v, Path)]
    return []


def _check_paths(args: argparse.Namespace) -> None:
    outputs = [
        (flag, p)
        for attr, flag in OUTPUT_OPTIONS.items()
        for p in _paths(getattr(args, attr, None))
    ]
    inputs = [p for attr, v in vars(args).items() if attr not in OUTPUT_OPTIONS for p in _paths(v)]
    seen: dict[str, str] = {}
    for flag, path in outputs:
        try:
            check_output_path(path, [p for p in inputs if p.exists()], what=flag)
        except ValueError as exc:
            raise CLIError(str(exc)) from None
        key = os.path.realpath(path)
        if key in seen:
            raise CLIError(
                f"{flag} {path} is also the path of {seen[key]}; give each output its own file"
            )
        seen[key] = flag


def check_args(args: argparse.Namespace) -> None:
    """Every shared check for the parsed ``args`` of one verb (raises CLIError, or
    :class:`vqtam._extras.MissingExtra`)."""
    extra = VERB_EXTRAS.get(args.verb)
    if extra is not None:
        require(extra, f"vqtam {args.verb}")
    _check_paths(args)
    _check_resources(args)


def missing_module_message(verb: str, exc: ModuleNotFoundError) -> str:
    """One line for a package that is not installed, with the extra that brings it."""
    name = exc.name or str(exc)
    extra = extra_of(name)
    if extra is None:
        return f"needs the Python package {name!r}, which is not installed"
    return f"needs the '{extra}' extra ({name} is not installed): pip install 'vqtam[{extra}]'"
