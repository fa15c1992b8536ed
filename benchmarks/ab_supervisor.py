"""The supervisor per 1 kHz control step, this checkout against an older commit, interleaved.

On a shared machine two benchmark processes minutes apart measure the load as much as the
code; this runs both versions in one process, path after path in turn, so they share it. The
older commit's ``src/vqtam`` is taken with ``git archive`` into a temporary folder and imported
as the package ``vqtam_ab`` (its absolute imports renamed). Rows: the default supervisor (the
mesh capsules with self-collision) and the skeleton model, 3 obstacles, the dense vertical
eight at 1 kHz (``bench_supervisor.py``'s set-up); the median, 25th and 75th percentiles of
this thread's CPU time per step (``check_setpoint`` + ``check_measurement``), and the load.

Run: ``PYTHONPATH=src python benchmarks/ab_supervisor.py REF [--repeats N]`` from the
repository (REF e.g. ``66fa979``, the commit before the one-call kernel). Never fails on time.
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

OBSTACLES = ["floor:z=0.05", "sphere:0.9,0.6,0.2,0.05", "box:-0.6,0.4,0.0,-0.2,0.8,0.6"]
_NAME = "vqtam_ab"


class _Model:
    memory = 1


def import_ref(ref: str, into: Path):
    """The package ``src/vqtam`` of commit ``ref``, imported as ``vqtam_ab``."""
    raw = subprocess.run(
        ["git", "archive", ref, "src/vqtam"], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(raw)) as tar:
        tar.extractall(into, filter="data")
    pkg = into / _NAME
    (into / "src" / "vqtam").rename(pkg)
    for f in pkg.rglob("*.py"):
        text = f.read_text()
        text = re.sub(r"\bfrom vqtam([. ])", rf"from {_NAME}\1", text)
        text = re.sub(r"\bimport vqtam\b", f"import {_NAME}", text)
        f.write_text(text.replace('"vqtam.', f'"{_NAME}.'))
    sys.path.insert(0, str(into))
    return importlib.import_module(f"{_NAME}.robot")


def run(robot, sup, path, times) -> None:
    plant = robot.KinematicPuma(0.0)
    sup.reset(plant, _Model(), path[0], 0.0, period=1e-3)
    for k, q in enumerate(path[1:], start=1):
        t0 = time.thread_time()
        a = sup.check_setpoint(q)
        b = sup.check_measurement(robot.Measurement(q, k * 1e-3))
        times.append(time.thread_time() - t0)
        if a is not None or b is not None:
            raise RuntimeError("the benchmark path collides")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ref", help="the older commit")
    parser.add_argument("--repeats", type=int, default=8)
    args = parser.parse_args()
    import vqtam.robot as new
    from vqtam.robot.loop.dense import dense_eight

    with tempfile.TemporaryDirectory() as tmp:
        old = import_ref(args.ref, Path(tmp))
        dense = dense_eight(new.get_eight("vertical_gerono"), 1e-3, 0.05, "jtraj")
        rows = {}
        for label, robot in ((args.ref, old), ("this checkout", new)):
            for geometry in ("mesh", "skeleton"):
                sup = robot.Supervisor(
                    obstacles=OBSTACLES, max_joint_step=None, novelty_threshold=None,
                    timeout=None, geometry=geometry,
                )  # fmt: skip
                run(robot, sup, dense[:30], [])  # compile outside the timing
                rows[f"{geometry}, {label}"] = (robot, sup, [])
        load0 = os.getloadavg()[0]
        for _ in range(args.repeats):
            for robot, sup, times in rows.values():
                run(robot, sup, dense, times)
        load = os.getloadavg()[0]
    print(f"supervisor per 1 kHz step, 3 obstacles, interleaved (load {load0:.1f} -> {load:.1f})")
    print(f"{'model, code':32s} {'median us':>9s} {'p25':>6s} {'p75':>6s}")
    for key, (_, _, t) in rows.items():
        p25, med, p75 = 1e6 * np.percentile(t, [25, 50, 75])
        print(f"{key:32s} {med:9.1f} {p25:6.1f} {p75:6.1f}")


if __name__ == "__main__":
    main()
