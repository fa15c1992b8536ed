"""The paper study's time budget: ``vqtam paper`` and ``vqtam paper --quick``, wall and CPU.

Issue 17 asks for the full study in <= 60 s and ``--quick`` in <= 15 s on a warm install of
the 2-core machine. This runs each as the user does (a subprocess of the installed ``vqtam``
next to this Python, into a temporary report folder), once warm-up first so that no kernel
compiles in the timed runs, and prints wall time, CPU time (user + system of the process and
its joblib workers, from ``resource.getrusage(RUSAGE_CHILDREN)``) and the load average before
and after each run, the target first. Run: ``PYTHONPATH=src python benchmarks/bench_study.py
[--quick-only] [--update-docs ROOT]`` (``perf:study``). It never fails on time.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: (label, arguments of ``vqtam paper``, target wall time in s)
RUNS = (
    ("vqtam paper --quick", ["--quick"], 15.0),
    ("vqtam paper (full study)", [], 60.0),
)


def _vqtam() -> str:
    here = Path(sys.executable).with_name("vqtam")
    return str(here) if here.exists() else (shutil.which("vqtam") or "vqtam")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def time_run(args: list[str]) -> tuple[float, float, float, float]:
    """Wall s, CPU s, load before, load after of one ``vqtam paper ARGS`` run."""
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        load0 = os.getloadavg()[0]
        c0, t0 = _children_cpu(), time.perf_counter()
        run = subprocess.run(
            [_vqtam(), "paper", *args, "--out", str(Path(tmp) / "report")],
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            raise SystemExit(f"vqtam paper {' '.join(args)} failed:\n{run.stderr[-2000:]}")
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    return wall, cpu, load0, os.getloadavg()[0]


def main(argv: list[str] | None = None) -> None:
    from vqtam.report.perf_docs import add_update_docs, check_update_docs, publish

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick-only", action="store_true", help="time --quick alone")
    add_update_docs(parser, "study")
    args = parser.parse_args(argv)
    check_update_docs(args)
    start = time.perf_counter()
    subprocess.run([_vqtam(), "warmup"], check=True, stdout=subprocess.DEVNULL)
    runs = RUNS[:1] if args.quick_only else RUNS
    print(f"the study's time budget ({os.cpu_count()} CPUs); warm install, `vqtam warmup` run")
    print(f"{'run':28s} {'wall/target':>11s} {'wall (s)':>9s} {'CPU (s)':>8s} {'load':>11s}")
    table = []
    for label, words, target in runs:
        wall, cpu, l0, l1 = time_run(words)
        print(f"{label:28s} {wall / target:10.2f}x {wall:9.1f} {cpu:8.1f} {l0:5.2f}->{l1:.2f}")
        table.append(
            (
                label,
                f"{wall / target:.2f}x",
                f"{wall:.1f}",
                f"{target:.0f}",
                f"{cpu:.1f}",
                f"{l0:.2f} -> {l1:.2f}",
                "yes" if wall <= target else "no",
            )
        )
    publish(
        args,
        "study",
        "benchmarks/bench_study.py",
        argv,
        table,
        head=("run", "wall / target", "wall (s)", "target (s)", "CPU (s)", "load", "met?"),
        notes=[
            "CPU: user + system of the study and its joblib workers; each run into a fresh "
            "temporary report folder after `vqtam warmup`"
        ],
        wall_s=time.perf_counter() - start,
    )


if __name__ == "__main__":
    main()
