"""Benchmark of the supervisor's collision check per control step, with 3 obstacles.

A control step asks the supervisor twice (the setpoint before it is sent, the measurement
after it is read); with obstacles both run the collision rule. Rows, every peer in the same run:

- the point check of issue 9's report (the arm's skeleton from the toolbox's ``fkine_all`` at
  the configuration only, what the supervisor did before the swept check): the peer;
- the skeleton's compiled point check and swept check (``geometry="skeleton"``, the model
  before issue 16: the DH polyline with a 50 mm radius);
- the mesh-based swept check (the default since issue 16: the capsules that contain the
  PUMA's link meshes, pedestal and gripper, :mod:`vqtam.robot.safety.arm_collision`), with and
  without self-collision, at 1 kHz: consecutive configurations of the dense vertical eight
  (at most 0.9 deg per tick), so one or two configurations per sweep;
- the mesh-based swept check of the paper's sparse loop: one state of the 9-state eight to
  the next (tens of degrees, tens of configurations per sweep).

Each row is the whole supervisor (every rule) per control step: ``check_setpoint`` +
``check_measurement``, median over the path, microseconds of CPU time (``--wall``: wall
clock); target <= 50 us at 1 kHz with 3 obstacles. Run: ``PYTHONPATH=src python
benchmarks/bench_supervisor.py [--quick] [--wall]``. It never fails on time.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from vqtam.robot import KinematicPuma, Measurement, Supervisor, get_eight
from vqtam.robot.loop.dense import dense_eight
from vqtam.robot.plants.kinematics import arm_points

#: The timer: this thread's CPU time (the machine is shared; wall-clock medians of a
#: descheduled process measure the queue), ``--wall`` for ``time.perf_counter``.
CLOCK = time.thread_time

OBSTACLES = ["floor:z=0.05", "sphere:0.9,0.6,0.2,0.05", "box:-0.6,0.4,0.0,-0.2,0.8,0.6"]


class _Model:
    memory = 1


def _toolbox_point_check(sup: Supervisor, q: np.ndarray) -> bool:
    """The pre-sweep rule: toolbox fkine_all at q, every obstacle, no compiled path."""
    pts, _ = arm_points(q, sup.robot_, sup.samples_per_link)
    return any((o.signed_distance(pts) - sup.link_radius).min() < 0 for o in sup.obstacles)


def per_step_us(path: np.ndarray, mode: str, repeats: int) -> float:
    """Median microseconds per control step (setpoint + measurement checks) along ``path``.

    ``mode``: "toolbox", "skeleton points", "skeleton swept", "mesh swept", "mesh swept, no
    self-collision".
    """
    plant = KinematicPuma(0.0)
    sup = Supervisor(
        obstacles=OBSTACLES,
        swept="swept" in mode,
        max_joint_step=None,
        novelty_threshold=None,
        timeout=None,
        geometry="mesh" if mode.startswith("mesh") else "skeleton",
        self_collision="no self" not in mode,
    )
    times = []
    for _ in range(repeats):
        sup.reset(plant, _Model(), path[0], 0.0, period=1e-3)
        for k, q in enumerate(path[1:], start=1):
            t0 = CLOCK()
            if mode == "toolbox":
                _toolbox_point_check(sup, q)
                _toolbox_point_check(sup, q)
            else:
                stop = sup.check_setpoint(q)
                stop = stop or sup.check_measurement(Measurement(q, k * 1e-3))
                if stop is not None:
                    raise RuntimeError(f"the benchmark path collides: {stop.message}")
            times.append(CLOCK() - t0)
    return 1e6 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--wall", action="store_true", help="wall clock, not CPU time")
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.perf_counter if args.wall else time.thread_time
    eight = get_eight("vertical_gerono")
    dense = dense_eight(eight, 1e-3, 0.05, "jtraj")[:: 2 if args.quick else 1]
    sparse = np.vstack([eight.cycle, eight.cycle[:1]])
    reps = 1 if args.quick else 3
    for mode in ("skeleton swept", "mesh swept"):  # compile the kernels outside the timing
        per_step_us(dense[:20], mode, 1)
    rows = [
        ("point check, toolbox fkine_all (issue 9)", "toolbox", dense, reps, "1 kHz"),
        ("skeleton point check (swept=False)", "skeleton points", dense, reps, "1 kHz"),
        ("skeleton swept check (before issue 16)", "skeleton swept", dense, reps, "1 kHz"),
        ("mesh swept, no self-collision", "mesh swept, no self", dense, reps, "1 kHz"),
        ("mesh swept + self-collision (default)", "mesh swept", dense, reps, "1 kHz"),
        ("mesh swept + self-collision (default)", "mesh swept", sparse, 20 * reps, "9-state"),
    ]
    t0, c0 = time.perf_counter(), time.process_time()
    timed = [(label, per_step_us(p, mode, r), where) for label, mode, p, r, where in rows]
    busy = (time.process_time() - c0) / max(time.perf_counter() - t0, 1e-9)
    peer = timed[0][1]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"supervisor per control step, 3 obstacles ({platform.processor() or 'cpu'}; "
        f"{'wall clock' if args.wall else 'CPU time'}; load {load:.1f}, CPU/wall {busy:.2f})"
    )
    print(f"{'check':42s} {'path':9s} {'us/step':>9s} {'vs issue 9':>11s}")
    for label, us, path in timed:
        print(f"{label:42s} {path:9s} {us:9.1f} {us / peer:10.2f}x")
    print("target: <= 50 us per control step at 1 kHz (the default mesh row at 1 kHz)")


if __name__ == "__main__":
    main()
