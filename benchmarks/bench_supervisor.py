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
  the next (tens of degrees, tens of configurations per sweep);
- the same default supervisor with the collision model's sweep run by the per-array kernel
  that issue 16 first shipped (:func:`~vqtam.robot.safety.capsule_kernels.sweep_packed`, 15
  arguments, no bounds on spheres, no kept answer), the peer of the one-call kernel
  (:func:`~vqtam.robot.safety.tick_kernel.sweep_tick`);
- the collision rule alone (``Supervisor.collision`` on the setpoint's and the measurement's
  motion, what a tick costs on top of the other rules), with either kernel.

Each supervisor row is the whole supervisor (every rule) per control step:
``check_setpoint`` + ``check_measurement``. Columns, ratios first: the row's time over the
issue-9 peer's and over the skeleton swept check's (the model before issue 16), then the
median over the path in microseconds of this thread's CPU time (``--wall``: wall clock), then
the process CPU time of the whole row over its steps (``time.process_time``, every thread,
the mean). Target: <= 50 us at 1 kHz with 3 obstacles (the default mesh row). The header gives
the 1-minute load average before and after. Run: ``PYTHONPATH=src python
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
from vqtam.robot.safety.capsule_kernels import sweep_packed
from vqtam.robot.safety.collision import _MAX_SWEEP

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


class _PerArrayKernel:
    """A mesh model whose compiled sweep is the per-array kernel issue 16 first shipped (the
    wrapper of that version of ``ArmCollision.sweep``): the peer of the one-call kernel."""

    def __init__(self, model) -> None:
        a, d, ca, sa, offset, mdh, base = model._dh
        self.model, g = model, model.geometry
        obs = np.ascontiguousarray(np.column_stack([model.kinds, model.pars]).reshape(-1, 7))
        self.args = (
            model.reach, _MAX_SWEEP, np.ascontiguousarray([a, d, ca, sa, offset]), mdh, base,
            model._caps, g.frame, obs, model.mask, model.pairs, model.clearance,
        )  # fmt: skip

    def sweep(self, q_a, q_b, spacing):
        q_b = np.asarray(q_b, dtype=float)
        swept = q_a is not None and spacing is not None
        q_a = q_b if q_a is None else np.asarray(q_a, dtype=float)
        r, m, dh, mdh, base, caps, frame, obs, mask, pairs, c = self.args
        n, i, what, idx, cap, dist = sweep_packed(
            q_a, q_b, spacing or 1.0, r, m, dh, mdh, base, caps, frame, obs, mask, pairs, c, swept
        )
        return None if i < 0 else self.model._hit(q_a, q_b, n, i, what, idx, cap, dist)


def per_step_us(path: np.ndarray, mode: str, repeats: int) -> tuple[float, float]:
    """Microseconds per control step (setpoint + measurement checks) along ``path``: the
    median of this thread's time (``CLOCK``), and the process CPU time over the steps.

    ``mode``: "toolbox", "skeleton points", "skeleton swept", "mesh swept", "mesh swept, no
    self-collision"; "... per-array kernel": the mesh model's sweep by the first kernel;
    "... rule only": the collision rule alone.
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
    cpu = 0.0
    for _ in range(repeats):
        sup.reset(plant, _Model(), path[0], 0.0, period=1e-3)
        if "per-array" in mode:
            sup.skeleton_ = _PerArrayKernel(sup.skeleton_)
        prev = path[0]
        c0 = time.process_time()
        for k, q in enumerate(path[1:], start=1):
            t0 = CLOCK()
            if mode == "toolbox":
                _toolbox_point_check(sup, q)
                _toolbox_point_check(sup, q)
            elif "rule only" in mode:
                stop = sup.collision(q, "setpoint", prev) or sup.collision(q, "measured", prev)
                if stop is not None:
                    raise RuntimeError(f"the benchmark path collides: {stop.message}")
                prev = q
            else:
                stop = sup.check_setpoint(q)
                stop = stop or sup.check_measurement(Measurement(q, k * 1e-3))
                if stop is not None:
                    raise RuntimeError(f"the benchmark path collides: {stop.message}")
            times.append(CLOCK() - t0)
        cpu += time.process_time() - c0
    return 1e6 * float(np.median(times)), 1e6 * cpu / len(times)


def main(argv: list[str] | None = None) -> None:
    from vqtam.report.perf_docs import add_update_docs, check_update_docs, publish

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--wall", action="store_true", help="wall clock, not CPU time")
    add_update_docs(parser, "supervisor")
    args = parser.parse_args(argv)
    check_update_docs(args)
    start = time.perf_counter()
    global CLOCK
    CLOCK = time.perf_counter if args.wall else time.thread_time
    eight = get_eight("vertical_gerono")
    dense = dense_eight(eight, 1e-3, 0.05, "jtraj")[:: 2 if args.quick else 1]
    sparse = np.vstack([eight.cycle, eight.cycle[:1]])
    reps = 1 if args.quick else 3
    for mode in ("skeleton swept", "mesh swept", "mesh swept, per-array kernel"):
        per_step_us(dense[:20], mode, 1)  # compile the kernels outside the timing
    mesh = "mesh swept + self-collision (default)"
    rows = [
        ("point check, toolbox fkine_all (issue 9)", "toolbox", dense, reps, "1 kHz"),
        ("skeleton point check (swept=False)", "skeleton points", dense, reps, "1 kHz"),
        ("skeleton swept check (before issue 16)", "skeleton swept", dense, reps, "1 kHz"),
        ("mesh swept, no self-collision", "mesh swept, no self", dense, reps, "1 kHz"),
        ("default mesh row, per-array kernel (peer)", "mesh swept, per-array kernel", dense,
         reps, "1 kHz"),
        (mesh, "mesh swept", dense, reps, "1 kHz"),
        (mesh, "mesh swept", sparse, 20 * reps, "9-state"),
        ("collision rule only, per-array kernel", "mesh swept, per-array kernel, rule only",
         dense, reps, "1 kHz"),
        ("collision rule only, one-call kernel", "mesh swept, rule only", dense, reps, "1 kHz"),
    ]  # fmt: skip
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    t0, c0 = time.perf_counter(), time.process_time()
    timed = [(label, *per_step_us(p, mode, r), where) for label, mode, p, r, where in rows]
    busy = (time.process_time() - c0) / max(time.perf_counter() - t0, 1e-9)
    peer, skeleton = timed[0][1], timed[2][1]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"supervisor per control step, 3 obstacles ({platform.processor() or 'cpu'}; "
        f"{'wall clock' if args.wall else 'CPU time'}; load {load0:.1f} -> {load:.1f}, "
        f"CPU/wall {busy:.2f})"
    )
    print(
        f"{'check':45s} {'path':8s} {'/issue 9':>8s} {'/skeleton':>9s} {'us/step':>8s} "
        f"{'CPU us':>7s}"
    )
    for label, us, cpu, path in timed:
        print(
            f"{label:45s} {path:8s} {us / peer:7.2f}x {us / skeleton:8.2f}x {us:8.1f} {cpu:7.1f}"
        )
    print("target: <= 50 us per control step at 1 kHz (the default mesh row at 1 kHz)")
    clock = "wall clock" if args.wall else "CPU time of this thread"
    publish(
        args,
        "supervisor",
        "benchmarks/bench_supervisor.py",
        argv,
        [
            (label, path, f"{us / peer:.2f}x", f"{us / skeleton:.2f}x", f"{us:.1f}", f"{cpu:.1f}")
            for label, us, cpu, path in timed
        ],
        head=("check", "path", "/issue 9", "/skeleton", "us/step", "CPU us"),
        notes=[
            f"3 obstacles, median over the path ({clock}); load {load0:.1f} -> {load:.1f} "
            f"during the rows, CPU/wall {busy:.2f}",
            "target: <= 50 us per control step at 1 kHz (the default mesh row at 1 kHz)",
        ],
        wall_s=time.perf_counter() - start,
        versions={"numpy": np.__version__},
    )


if __name__ == "__main__":
    main()
