"""What a new user waits for: a pip install and its first runs, and a fresh clone's ``./run``.

Issue 18 (item 4) asks that the first run be fast for pip users too and that the README give
the timings for a pip install as well as for ``./run``. This does what such a user does, each
step a subprocess timed by wall clock and by CPU (user + system of it and its children,
``resource.getrusage(RUSAGE_CHILDREN)``), the load average beside it:

1. ``python3 -m venv`` in a temporary folder and ``pip install 'ROOT[study]'`` (a regular, not
   an editable, install: the package registry's wheels and this checkout built as a wheel);
2. ``vqtam paper --quick`` right after the install (numba compiles each kernel at its first
   call and caches it next to the installed modules);
3. the same again (the kernels cached);
4. ``vqtam warmup`` on a cold cache (the numba cache files of the installed package removed),
   then ``vqtam paper --quick`` after it;
5. with ``--clone``: ``git clone ROOT`` (its committed HEAD) and the README's main command
   ``./run paper`` there twice (the first bootstraps ``.venv`` from the lock file and runs
   ``vqtam warmup``; the second is the warm run).

Run: ``PYTHONPATH=src python benchmarks/bench_first_run.py [--clone] [--update-docs ROOT]``
(``perf:first_run``). It needs the package registry for the installs and never fails on time.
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

ROOT = Path(__file__).resolve().parents[1]


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(label: str, cmd: list[str], cwd: Path, env: dict | None = None) -> tuple:
    """One row: label, wall s, CPU s, load before -> after; exits when the command fails."""
    load0 = os.getloadavg()[0]
    c0, t0 = _children_cpu(), time.perf_counter()
    run = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if run.returncode != 0:
        raise SystemExit(f"{label}: `{' '.join(cmd)}` failed:\n{run.stderr[-3000:]}")
    row = (label, f"{wall:.1f}", f"{cpu:.1f}", f"{load0:.2f} -> {os.getloadavg()[0]:.2f}")
    print(f"{row[0]:64s} {row[1]:>8s} {row[2]:>8s}  {row[3]}", flush=True)
    return row


def drop_numba_cache(venv: Path) -> int:
    """Remove the numba cache files (``*.nbi``, ``*.nbc``) of the installed vqtam; how many."""
    n = 0
    for site in venv.glob("lib/python*/site-packages/vqtam"):
        for f in [*site.rglob("*.nbi"), *site.rglob("*.nbc")]:
            f.unlink()
            n += 1
    return n


def pip_rows(tmp: Path, extra: str) -> list[tuple]:
    venv = tmp / "venv"
    subprocess.run(["python3", "-m", "venv", str(venv)], check=True)
    vq = str(venv / "bin" / "vqtam")
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet"]
    rows = [
        timed(f"pip install '.[{extra}]' into a fresh venv", [*pip, f"{ROOT}[{extra}]"], tmp),
    ]
    quick = [vq, "paper", "--quick", "--out"]
    rows.append(timed("vqtam paper --quick, first run after the install", [*quick, "r1"], tmp))
    rows.append(timed("vqtam paper --quick, second run (kernels cached)", [*quick, "r2"], tmp))
    if drop_numba_cache(venv) == 0:
        raise SystemExit("found no numba cache files in the installed package")
    rows.append(timed("vqtam warmup, cold cache", [vq, "warmup"], tmp))
    rows.append(timed("vqtam paper --quick after vqtam warmup", [*quick, "r3"], tmp))
    return rows


def clone_rows(tmp: Path) -> list[tuple]:
    clone = tmp / "clone"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=clone, capture_output=True, text=True
    ).stdout.strip()
    env = {k: v for k, v in os.environ.items() if k not in ("VQTAM_VENV", "PYTHONPATH")}
    run = ["./run", "paper", "--out"]
    first = f"./run paper on a fresh clone ({head}): bootstrap + the full study"
    return [
        timed(first, [*run, "rep1"], clone, env),
        timed("./run paper, second run (warm .venv)", [*run, "rep2"], clone, env),
    ]


def main(argv: list[str] | None = None) -> None:
    sys.path.insert(0, str(ROOT / "src"))
    from vqtam.report.perf_docs import add_update_docs, check_update_docs, publish

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extra", default="study", help="the extra to install (default study)")
    parser.add_argument("--clone", action="store_true", help="also ./run paper on a fresh clone")
    add_update_docs(parser, "first_run")
    args = parser.parse_args(argv)
    check_update_docs(args)
    start = time.perf_counter()
    print(f"{'step':64s} {'wall (s)':>8s} {'CPU (s)':>8s}  load")
    with tempfile.TemporaryDirectory(prefix="bench-first-run-") as tmp:
        rows = pip_rows(Path(tmp), args.extra)
        if args.clone:
            rows += clone_rows(Path(tmp))
    publish(
        args,
        "first_run",
        "benchmarks/bench_first_run.py",
        argv,
        rows,
        head=("step", "wall (s)", "CPU (s)", "load"),
        notes=[
            "each step a subprocess, in order; CPU: user + system of it and its children; "
            "the installs take the package registry's wheels"
        ],
        wall_s=time.perf_counter() - start,
    )


if __name__ == "__main__":
    if shutil.which("python3") is None:
        raise SystemExit("python3 is needed on PATH (the interpreter a new user has)")
    main()
