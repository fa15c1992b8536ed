"""Learning-from-demonstration verb: ``vqtam bench-lfd``.

Runs the LASA handwriting comparison (:mod:`vqtam.lfd.bench`) and writes its report
(:mod:`vqtam.lfd.report`) to ``--out`` (default ``lfd-report``).
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from .errors import CLIError
from .types import names, nonneg_int, positive_int

__all__ = ["register"]


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces this run (what the report prints)."""
    parts = ["vqtam", "bench-lfd", "--out", str(args.out)]
    if args.quick:
        parts.append("--quick")
    if args.shapes:
        parts += ["--shapes", ",".join(args.shapes)]
    if args.methods:
        parts += ["--methods", ",".join(args.methods)]
    if args.seed:
        parts += ["--seed", str(args.seed)]
    if getattr(args, "update_docs", None) is not None:
        parts += ["--update-docs", str(args.update_docs)]
    return " ".join(shlex.quote(p) for p in parts)


def _docs_root(args: argparse.Namespace) -> Path | None:
    """``--update-docs ROOT`` checked before the run: the whole default benchmark, a root."""
    if args.update_docs is None:
        return None
    from ..report.docs_blocks import check_markers

    if args.quick or args.shapes or args.methods or args.seed:
        raise CLIError(
            "--update-docs rewrites the docs from the whole default benchmark; drop --quick, "
            "--shapes, --methods and --seed"
        )
    root = Path(args.update_docs)
    if not ((root / "README.md").is_file() and (root / "docs").is_dir()):
        raise CLIError(
            f"--update-docs must name the repository root (README.md and docs/), got '{root}'"
        )
    try:
        check_markers(root, ["lfd"])
    except ValueError as exc:
        raise CLIError(f"--update-docs: {exc}") from None
    return root


def _cmd_bench_lfd(args: argparse.Namespace) -> int:
    from ..lfd.bench import QUICK_SHAPES, LfdProtocol, run_benchmark
    from ..lfd.data import lasa_shapes
    from ..lfd.methods import METHODS, MethodUnavailable, make_method
    from ..report import check_out_dir

    if args.list:
        print("shapes: " + ", ".join(lasa_shapes()))
        for name in METHODS:
            try:
                make_method(name)
                state = "available"
            except MethodUnavailable as exc:
                state = f"not available: {exc}"
            print(f"method {name}: {state}")
        return 0
    shapes = args.shapes
    if shapes is None and args.quick:
        shapes = list(QUICK_SHAPES)
    # Check the names, the docs and the output folder before the long work.
    docs_root = _docs_root(args)
    try:
        out = check_out_dir(args.out)
    except (OSError, ValueError) as exc:
        raise CLIError(str(exc).replace("report folder", "--out", 1)) from None
    try:
        result = run_benchmark(
            shapes,
            args.methods,
            LfdProtocol(seed=args.seed),
            n_jobs=args.jobs,
            progress=not args.no_progress,
        )
    except ValueError as exc:
        text = str(exc)
        for what in ("shapes", "methods"):
            if text.startswith(f"{what}:"):
                text = f"--{what}" + text[len(what) :]
        raise CLIError(text) from None
    from ..lfd.report import headline, write_lfd_report

    try:
        write_lfd_report(out, result, command=_command(args), progress=not args.no_progress)
    except (OSError, ValueError) as exc:
        raise CLIError(str(exc).replace("report folder", "--out", 1)) from None
    if docs_root is not None:
        from ..lfd.docs_numbers import numbers_of_result
        from ..report.docs_blocks import update_family

        try:
            changed = update_family(docs_root, "lfd", numbers_of_result(result, _command(args)))
        except (OSError, ValueError) as exc:
            raise CLIError(f"--update-docs: {exc}") from None
        print("docs: rewrote " + ", ".join(str(p) for p in changed))
    rows = headline(result)
    cols = ["method", "nrmse (mm)", "dtw (mm)", "final (mm)", "reached target", "within 1 mm"]
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in cols]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).ljust(w) for c, w in zip(cols, widths, strict=True)))
    for m, why in result.skipped.items():
        print(f"skipped {m}: {why}")
    print(
        f"{len(result.shapes)} shapes x {len(result.methods)} methods in {result.wall_s:.1f} s "
        f"(mean ± std (median) over shapes); report: {out / 'report.html'}"
    )
    return 0


def register(sub) -> None:
    """Add ``bench-lfd`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "bench-lfd",
        help="compare VQTAM with DMP, ProMP and GMR on the LASA handwriting data set",
        description="For every LASA shape, train on 6 demonstrations, reproduce the 7th from "
        "its start; NRMSE, DTW distance and final-point error of every method in one table, "
        "with figures, written to --out (report.html, report.md, PNG, CSV, JSON).",
    )
    p.add_argument(
        "--out", type=Path, default=Path("lfd-report"), help="report folder (lfd-report)"
    )
    p.add_argument(
        "--shapes", type=names, metavar="NAME,...", help="LASA shapes (default: all 30)"
    )
    p.add_argument(
        "--methods", type=names, metavar="NAME,...", help="methods (default: all available)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="4 shapes (Angle, GShape, Multi_Models_1, Sine), same settings",
    )
    p.add_argument(
        "--jobs", type=positive_int, default=None, help="worker processes (one per core)"
    )
    p.add_argument("--seed", type=nonneg_int, default=0, help="base random_state (0)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--list", action="store_true", help="list shapes and methods, then exit")
    p.add_argument(
        "--update-docs",
        metavar="ROOT",
        help="also write ROOT/docs/lfd_numbers.json and rewrite the docs' lfd:* blocks",
    )
    p.set_defaults(func=_cmd_bench_lfd)
