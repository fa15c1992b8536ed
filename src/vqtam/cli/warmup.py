"""``vqtam warmup``: compile the numba kernels now, not in the first real run.

See :mod:`vqtam.warmup` for what is compiled; ``./run`` calls this verb after installing.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["register"]


def _cmd_warmup(args: argparse.Namespace) -> int:
    from ..warmup import steps_for_installed, warm_up

    seconds = warm_up(progress=not args.no_progress)
    extras = sorted({e for _, e, _ in steps_for_installed() if e is not None})
    what = "core" + "".join(f", {e}" for e in extras)
    print(f"vqtam: kernels ready for {what} ({seconds:.1f} s)", file=sys.stderr)
    return 0


def register(sub) -> None:
    """Add ``warmup`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "warmup",
        help="compile the numba kernels once (the first run after an install is then fast)",
        description="Compile, on tiny inputs, the numba kernels of the core and of every "
        "installed extra (robot: collision checks; lfd: DTW). The machine code is cached "
        "on disk, so every later run, and every later warmup, only loads it.",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar or lines")
    p.set_defaults(func=_cmd_warmup)
