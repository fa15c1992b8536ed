"""The paper study verb: ``vqtam paper``, the README's main job.

Runs every experiment of :mod:`vqtam.study` on the embedded simulated PUMA 560 and writes the
report (``--out``, default ``report``): report.html (self-contained), report.md, the figures as
PNG, every table as CSV and the numbers as JSON. User errors (``--seeds 0``, an unwritable or
foreign ``--out``, an unreachable Dask scheduler) are one line and exit status 2; an
interrupted run leaves no half-written report.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import sys
import time
from pathlib import Path

from .errors import CLIError

__all__ = ["register"]


def _cpu_s() -> float:
    """CPU time this process has used so far (user + sys, children excluded), seconds."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


#: When this module was imported (perf_counter), and the CPU time used by then: the
#: interpreter's start and the imports before it. The study's start is taken as the import
#: less that CPU time. Not the process's start time (/proc): ``./run paper`` checks (and may
#: set up) the environment in bash and then ``exec``s the vqtam command in the same process,
#: so that start would count the environment (the setup's pip runs are child processes and
#: are not in this CPU time).
_T_IMPORT = time.perf_counter()
_CPU_AT_IMPORT = _cpu_s()


def _warm_up() -> None:
    """Import the robot toolbox and solve the eights while the workers run the trials."""
    try:
        from ..robot import figure_eights
        from ..robot.figures.states import _figure  # noqa: F401 - imports matplotlib's Agg canvas

        figure_eights()
    except Exception:
        pass


def _import_study() -> int:
    """In a worker: import what the study's trials import (the stack, about 2 s of CPU)."""
    from ..study.runner import run  # noqa: F401

    return os.getpid()


def _start_workers(n_jobs: int) -> None:
    """Start the study's ``n_jobs`` joblib workers and have each import the study.

    Run on a thread while this process imports the study itself: the workers' imports then
    overlap this one's instead of following it (``import vqtam.cli`` imports numpy alone, the
    package's public names are loaded at first use). The trials reuse these workers (joblib's
    reusable loky executor, same ``n_jobs``); a failure here only means that the trials start
    their workers themselves.
    """
    try:
        from joblib import Parallel, delayed

        from .._workers import run_in_worker

        me = os.getpid()
        Parallel(n_jobs=n_jobs)(delayed(run_in_worker)(me, _import_study) for _ in range(n_jobs))
    except Exception:
        pass


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    return value


def _command(args: argparse.Namespace) -> str:
    """The command line that reruns this study (what the report prints)."""
    parts = ["vqtam", "paper", "--out", str(args.out)]
    if args.quick:
        parts.append("--quick")
    if args.seeds is not None:
        parts += ["--seeds", str(args.seeds)]
    if args.plant != "dynamic":
        parts += ["--plant", args.plant]
    if getattr(args, "second_seeds", False):
        parts.append("--second-seeds")
    return " ".join(shlex.quote(p) for p in parts)


def _default_jobs() -> int:
    """One worker process per core, at most 2, for the full study and ``--quick`` alike.

    ``--quick`` ran serially while starting the workers cost more than they saved; with E8,
    E9 and the figures drawn in the workers it no longer does (quiet 2-core machine: 12.6-14.1 s
    with 2 workers against 15.4-15.9 s serially, the budget being 15 s).
    """
    import os

    return max(1, min(2, os.cpu_count() or 1))


#: CPU seconds one seed of the full study takes (about 95 s for 20 seeds, docs/study.md),
#: and the longest study ``paper`` starts, CPU seconds.
_CPU_S_PER_SEED = 5.0
_MAX_CPU_S = 24 * 3600.0


def _check_request(args: argparse.Namespace) -> None:
    """Refuse, before any work, a number of seeds whose study would not end in a day."""
    if args.seeds is None:
        return
    cpu = _CPU_S_PER_SEED * args.seeds
    if cpu > _MAX_CPU_S:
        most = int(_MAX_CPU_S // _CPU_S_PER_SEED)
        raise CLIError(
            f"--seeds {args.seeds} would take about {cpu / 3600:,.0f} h of CPU (about "
            f"{_CPU_S_PER_SEED:g} s per seed); at most {most:,} seeds (24 h) are started: "
            "ask for fewer seeds"
        )


def _cmd_paper(args: argparse.Namespace) -> int:
    t_start = _T_IMPORT - _CPU_AT_IMPORT
    from ..report import check_out_dir

    if args.seeds is not None and args.seeds < 1:
        raise CLIError(f"--seeds must be a whole number >= 1, got {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise CLIError(f"--jobs must be a whole number >= 1, got {args.jobs}")
    _check_request(args)
    try:
        out = check_out_dir(args.out)
    except (OSError, ValueError) as exc:
        raise CLIError(str(exc).replace("report folder", "--out", 1)) from None
    docs_root = None
    if args.update_docs is not None:
        docs_root = Path(args.update_docs)
        if args.quick or args.seeds is not None or args.plant != "dynamic":
            raise CLIError(
                "--update-docs rewrites the docs from the full default study; drop --quick, "
                "--seeds and --plant"
            )
        if not (docs_root / "README.md").is_file() or not (docs_root / "docs").is_dir():
            raise CLIError(
                f"--update-docs must name the repository root (README.md and docs/), got "
                f"{str(docs_root)!r}"
            )
        from ..study.report.docs_blocks import check_markers

        try:
            check_markers(docs_root)
        except ValueError as exc:
            raise CLIError(f"--update-docs: {exc}") from None
    if args.dask_scheduler is not None:
        from ..study.runner.sweep import check_scheduler

        try:
            n_workers = check_scheduler(args.dask_scheduler)
        except (ConnectionError, ValueError) as exc:
            raise CLIError(f"--dask-scheduler: {exc}") from None
        if not args.no_progress:
            print(f"Dask scheduler {args.dask_scheduler}: {n_workers} workers", file=sys.stderr)

    n_jobs = args.jobs or _default_jobs()
    cores = os.cpu_count() or 1
    if n_jobs > cores and args.dask_scheduler is None:
        print(f"vqtam paper: --jobs {n_jobs}: capped at the {cores} cores here", file=sys.stderr)
        n_jobs = cores
    from ..study.runner.forked import can_fork, forked_workers

    local = n_jobs > 1 and args.dask_scheduler is None
    spawn = None
    if local and not can_fork():
        import threading

        spawn = threading.Thread(target=_start_workers, args=(n_jobs,), daemon=True)
        spawn.start()

    from ..study import StudySettings, run_study, write_study_report  # noqa: F401 - before a fork

    settings = (StudySettings.quick if args.quick else StudySettings.default)(args.seeds)
    settings = settings.with_plant(args.plant)
    if spawn is not None:
        spawn.join()
    with contextlib.ExitStack() as stack:
        forked = False
        if local and spawn is None:
            _import_study()  # what the forked workers then need not import
            forked = stack.enter_context(forked_workers(n_jobs))
        status = _run_and_write(args, t_start, out, docs_root, settings, n_jobs)
    # no joblib workers or temporary folders to clean up: the console command may end at
    # once (vqtam.cli._end_at_once)
    args.end_at_once = forked or (n_jobs == 1 and args.dask_scheduler is None)
    return status


def _run_and_write(args, t_start, out, docs_root, settings, n_jobs) -> int:
    """The study's trials, the report and the summary lines (:func:`_cmd_paper`'s work)."""
    from ..study import run_study, write_study_report

    warm = None
    if n_jobs > 1 or args.dask_scheduler is not None:
        import threading

        warm = threading.Thread(target=_warm_up, daemon=True)
        warm.start()
    t_setup = time.perf_counter()
    try:
        result = run_study(
            settings,
            n_jobs=n_jobs,
            dask_scheduler=args.dask_scheduler,
            progress=not args.no_progress,
        )
    except ConnectionError as exc:
        raise CLIError(f"--dask-scheduler: {exc}") from None
    if warm is not None:
        warm.join()
    timings = {
        "start-up (the vqtam command's start to the first trial)": t_setup - t_start,
        "trials": result.compute_s,
    }
    second = None
    if args.second_seeds:
        from dataclasses import replace

        from ..study import evaluate_claims

        t2 = time.perf_counter()
        other = run_study(
            replace(settings, base_seed=settings.base_seed + 1),
            n_jobs=n_jobs,
            dask_scheduler=args.dask_scheduler,
            progress=not args.no_progress,
        )
        second = (other.settings.base_seed, evaluate_claims(other))
        timings["second seed set (trials and claims)"] = time.perf_counter() - t2
    try:
        path, claims, timings = write_study_report(
            out,
            result,
            command=_command(args),
            timings=timings,
            n_jobs=1 if args.dask_scheduler else n_jobs,  # local workers are warm only then
            second=second,
        )
    except (OSError, ValueError) as exc:
        raise CLIError(str(exc).replace("report folder", "--out", 1)) from None
    if docs_root is not None:
        from ..study.report.docs_blocks import (
            DOCS_NUMBERS,
            UPDATE_COMMAND,
            doc_numbers,
            update_docs,
            write_numbers,
        )

        numbers = doc_numbers(claims, None, result, UPDATE_COMMAND)
        write_numbers(docs_root / DOCS_NUMBERS, numbers)
        changed = update_docs(docs_root, numbers)
        print(
            f"docs: {docs_root / DOCS_NUMBERS} written; blocks rewritten in "
            f"{', '.join(p.name for p in changed) or 'no file (already the run)'}"
        )
    total = time.perf_counter() - t_start
    width = max(len(c.id) for c in claims)
    for c in claims:
        print(f"{c.id.ljust(width)}  {c.verdict:<15} {c.measured}")
    parts = ", ".join(f"{k.split(' (')[0]} {v:.1f} s" for k, v in timings.items())
    print(
        f"{settings.n_seeds} seeds x 4 eights, {result.backend}: {parts}; total {total:.1f} s. "
        f"Report: {path / 'report.html'}"
    )
    return 0


def register(sub) -> None:
    """Add ``paper`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "paper",
        help="run the paper's experiments on the simulated PUMA 560 and write the report",
        description="Every experiment of the VQTAM paper (memory order, input noise against "
        "the look-up table and CTH, neighbourhoods, robustness, costs) on the simulated PUMA "
        "560, with 95 % confidence intervals over seeds and a verdict on each claim, written "
        "to --out (report.html, report.md, PNG, CSV, JSON).",
    )
    p.add_argument("--out", type=Path, default=Path("report"), help="report folder (report)")
    p.add_argument(
        "--seeds",
        type=_positive,
        default=None,
        metavar="N",
        help="seeds per eight (default 20; --quick: 5)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the short study: 5 seeds, shorter grids, 1 dynamic seed (at most 15 s)",
    )
    p.add_argument(
        "--jobs",
        type=_positive,
        default=None,
        metavar="N",
        help="worker processes (default: one per core, at most 2)",
    )
    p.add_argument(
        "--dask-scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the trials on this Dask scheduler (tcp://host:8786); same results",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--update-docs",
        nargs="?",
        const=".",
        default=None,
        metavar="ROOT",
        help="after the full study, write ROOT/docs/study_numbers.json and rewrite the study's "
        "generated blocks of ROOT/README.md and ROOT/docs/*.md (ROOT: the repository, default .)",
    )
    p.add_argument(
        "--second-seeds",
        action="store_true",
        help="also run the study on a second seed set (base seed + 1) and report whether each "
        "verdict is the same (doubles the trials' time)",
    )
    p.add_argument(
        "--plant",
        choices=("dynamic", "mujoco"),
        default="dynamic",
        help="plant of E6's robot conditions: the toolbox's dynamics (default, inside the "
        "study's time budget) or the MuJoCo PUMA with torque limits and encoders (1 s per "
        "setpoint; the full study takes about 1.5x the CPU time)",
    )
    p.set_defaults(func=_cmd_paper)
