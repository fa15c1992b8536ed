"""Benchmark of the MuJoCo PUMA 560: simulated seconds per wall second at 1 kHz.

Prints one table, ratio first, with the toolbox plants measured in the same run on the same
moves (the eight's states, 1 s per setpoint, 2 kg payload):

- :class:`vqtam.robot.plants.mujoco.MujocoPuma`: physics, encoders, computed-torque servo on the
  nominal model (``mj_inverse``) and torque limits at every 1 ms step; without obstacles, with
  three (floor, sphere, box: checked at every physics step, off the path) and with friction;
- :class:`vqtam.robot.DynamicPuma` (the toolbox's rigid-body dynamics through its C ``frne``,
  same 1 kHz, no limits, no sensors) and :class:`vqtam.robot.KinematicPuma` (no physics: its
  1 s command costs one Gaussian draw).

Both wall time and the process's CPU time are given (the machine may be shared); the target
is >= 20x real time. Run: ``PYTHONPATH=src python benchmarks/bench_mujoco.py [--quick]``. It
never fails on time.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from vqtam.robot import DynamicPuma, KinematicPuma, figure_eights

TARGET = 20.0
OBSTACLES = ["floor:z=0.02", "sphere:-0.6,0.6,0.3,0.1", "box:-0.9,-0.9,0.0,-0.6,-0.6,0.4"]


def _run(plant, moves) -> tuple[float, float, float]:
    """Simulated seconds, wall seconds and CPU seconds of ``moves`` on ``plant``."""
    sim0 = getattr(plant, "sim_time", 0.0)
    w0, c0 = time.perf_counter(), time.process_time()
    for q in moves:
        plant.command(q)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    sim = getattr(plant, "sim_time", len(moves) * getattr(plant, "period", 1.0)) - sim0
    return sim, wall, cpu


def rows(n_moves: int) -> list[tuple]:
    from vqtam.robot.plants.mujoco import MujocoPuma

    eight = figure_eights()[0]
    moves = np.vstack([eight.joints[1:]] * (n_moves // 8 + 1))[:n_moves]
    q0 = eight.joints[0]
    plants = [
        ("MujocoPuma", lambda: MujocoPuma(payload_kg=2.0, q0=q0)),
        (
            "MujocoPuma + 3 obstacles",
            lambda: MujocoPuma(payload_kg=2.0, q0=q0, obstacles=OBSTACLES),
        ),
        ("MujocoPuma, friction on", lambda: MujocoPuma(payload_kg=2.0, q0=q0, friction=True)),
        ("DynamicPuma (toolbox rne)", lambda: DynamicPuma(payload_kg=2.0, q0=q0)),
        ("KinematicPuma (no physics)", lambda: KinematicPuma(0.5, random_state=0, q0=q0)),
    ]
    measured = {}
    for name, make in plants:
        plant = make()
        plant.command(moves[0])  # warm: first calls, caches
        sim, wall, cpu = _run(plant, moves)
        measured[name] = (sim / wall, sim / cpu, 1e6 * cpu / max(sim / 1e-3, 1))
    ref = measured["DynamicPuma (toolbox rne)"]
    out = []
    for name, (rt_wall, rt_cpu, us) in measured.items():
        ratio = rt_cpu / ref[1]
        out.append((name, ratio, rt_wall, rt_cpu, us))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8 moves instead of 32")
    args = parser.parse_args(argv)
    n = 8 if args.quick else 32
    table = rows(n)
    print(
        f"bench_mujoco: Python {platform.python_version()}, numpy {np.__version__}, "
        f"{n} setpoint moves of 1 s (1000 steps of 1 ms each), 2 kg payload"
    )
    head = (
        f"{'plant':30s} {'ratio':>8s} {'sim/wall':>9s} {'sim/CPU':>9s} {'CPU us/step':>12s}"
        "  (ratio: sim/CPU against DynamicPuma)"
    )
    print(head)
    print("-" * len(head))
    for name, ratio, rt_wall, rt_cpu, us in table:
        print(f"{name:30s} {ratio:8.2f} {rt_wall:9.1f} {rt_cpu:9.1f} {us:12.1f}")
    mj = [r for r in table if r[0].startswith("MujocoPuma")]
    worst_wall, worst_cpu = min(r[2] for r in mj), min(r[3] for r in mj)
    met = "met" if worst_cpu >= TARGET else "not met"
    print(
        f"target >= {TARGET:g}x real time for every MuJoCo row: {met} (slowest "
        f"{worst_cpu:.1f}x per CPU second, {worst_wall:.1f}x per wall second on this machine)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
