"""Checks of a robot verb's request, made before (or right after) its work.

``plot``: the default output is checked like a named one and a long log is subsampled to
:data:`MAX_PANELS` panels and :data:`MAX_FRAMES` frames with a one-line note; ``reproduce``:
a run that ran out of memory is an error (exit 2), never a stop reported with exit 0.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import CLIError

__all__ = ["MAX_FRAMES", "MAX_PANELS", "check_plot_outputs", "refuse_memory_stop", "subsample"]


def refuse_memory_stop(log, path: Path) -> None:
    """A run that ran out of memory is an error (exit 2), not a stop like a fault's."""
    if "MemoryError" in log.stop_message:
        raise CLIError(
            f"out of memory at step {log.stop_step} ({log.stop_reason}); {path} holds the "
            f"{log.n_steps} steps done: ask for fewer steps or a shorter duration"
        )


#: Most panels of ``plot --states`` and frames of ``plot --gif`` (a longer log is subsampled:
#: 2,000 panels took 2.9 GB and more than 100 s).
MAX_PANELS, MAX_FRAMES = 36, 240


def subsample(traj: np.ndarray, most: int, flag: str, what: str) -> np.ndarray:
    """At most ``most`` evenly spaced states of ``traj``, the first and the last kept; says so
    in one line on stderr when it drops any."""
    n = len(traj)
    if n <= most:
        return traj
    keep = np.unique(np.linspace(0, n - 1, most).round().astype(int))  # both ends kept
    print(
        f"vqtam plot: {flag}: {n} states, drawn about every {(n - 1) / (most - 1):.3g}th "
        f"({len(keep)} {what}, at most {most}; the first and the last kept)",
        file=sys.stderr,
    )
    return traj[keep]


def check_plot_outputs(args: argparse.Namespace, out: Path) -> None:
    """Refuse a default output (LOG with .png) that is the log, a non-file, or --states/--gif."""
    import os

    from ..io import check_output_path

    flag = f"-o/--output (default {out})"
    try:
        check_output_path(out, [args.log], what=flag)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    for other, path in (("--states", args.states), ("--gif", args.gif)):
        if path is not None and os.path.realpath(path) == os.path.realpath(out):
            raise CLIError(
                f"{other} {path} is also the path of {flag}; give each output its own file "
                "(-o PNG names the first)"
            )
