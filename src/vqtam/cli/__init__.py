"""Command-line interface: ``vqtam VERB ...``.

Each group of verbs lives in its own module with a ``register(subparsers)`` function, so the
command line reads like the package: :mod:`vqtam.cli.core` (fit, rollout), and later robot,
study and learning-from-demonstration verbs. Errors the user can fix are printed as one line
and exit with status 2; nothing a user types produces a traceback.

Before a verb runs, :func:`main` checks what every verb shares (:mod:`vqtam.cli.guards`): the
optional extra the verb needs is installed, no output path is one of the inputs or a device,
and the sizes asked for fit in memory.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .errors import CLIError

__all__ = ["CLIError", "build_parser", "main"]

# Modules that contribute verbs, in the order they appear in ``vqtam --help``.
_VERB_MODULES = (
    "vqtam.cli.core",
    "vqtam.cli.robot",
    "vqtam.cli.robot_xml",
    "vqtam.cli.lfd",
    "vqtam.cli.study",
    "vqtam.cli.warmup",
)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (the usage is one ``--help`` away)."""

    def error(self, message: str):
        from ..io.safe import shorten_line

        line = shorten_line(message)
        self.exit(2, f"{self.prog}: error: {line} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every registered verb."""
    from .._version import __version__

    parser = _Parser(
        prog="vqtam",
        description="Learn, predict and reproduce trajectories with VQTAM "
        "(Vector-Quantized Temporal Associative Memory on Kohonen's SOM).",
    )
    parser.add_argument("--version", action="version", version=f"vqtam {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    sub.required = True
    for name in _VERB_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def _error(verb: str, text: str) -> int:
    from ..io.safe import shorten_line

    line = shorten_line(str(text)) or "failed"
    print(f"vqtam {verb}: error: {line}", file=sys.stderr)
    return 2


def _end_at_once(status: int) -> None:
    """End the ``vqtam`` process now, its output flushed, without the interpreter's teardown.

    For a verb whose work is all written when it returns (``paper``: the report renamed into
    place, its forked workers stopped and reaped): tearing down the interpreter (freeing
    numpy, scipy, numba, matplotlib and the robot toolbox module by module) took 0.7-1.0 s
    of ``vqtam paper --quick``'s wall time on the loaded 2-core test machine, against 0.1 s
    for this. Only the console command does it (``main()`` without ``argv``); a caller of
    ``main([...])`` gets the status back.
    """
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    from .guards import check_args, missing_module_message

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        check_args(args)
        status = int(args.func(args) or 0)
        if argv is None and getattr(args, "end_at_once", False):
            _end_at_once(status)
        return status
    except CLIError as exc:
        return _error(args.verb, str(exc))
    except ModuleNotFoundError as exc:
        return _error(args.verb, missing_module_message(args.verb, exc))
    except ImportError as exc:  # MissingExtra and friends: the message says what to install
        return _error(args.verb, str(exc))
    except MemoryError as exc:
        return _error(
            args.verb,
            f"out of memory{f' ({exc})' if str(exc) else ''}: ask for less (fewer neurons, "
            "iterations or steps, a shorter settle time)",
        )
    except RecursionError:
        return _error(args.verb, "input nested too deeply to process")
    except (ValueError, TypeError, OSError, OverflowError) as exc:
        return _error(args.verb, str(exc))
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM/SIGHUP during a run (robot.signals)
        signum = getattr(exc, "signum", 2)
        name = getattr(exc, "name", "interrupted")
        print(f"vqtam {args.verb}: {'interrupted' if signum == 2 else name}", file=sys.stderr)
        return 128 + signum


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
