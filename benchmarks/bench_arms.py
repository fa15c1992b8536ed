"""Benchmark of the arm plants: the dynamic plant's 1 kHz step and eight placement, per arm.

Prints one table, the PUMA 560 (the paper's arm, :class:`vqtam.robot.DynamicPuma`) as the peer
measured in the same run, in CPU time (``time.process_time``, user + sys):

- DynamicArm, computed torque, one 1 kHz control step (us) and simulated seconds per CPU
  second, for the Panda (7 joints) and the UR5 against the PUMA;
- place_eight (ikine_LM along the 9 states, every check) against the PUMA's analytic eights.

Run: ``PYTHONPATH=src python benchmarks/bench_arms.py [--quick]``. It never fails on time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from vqtam.robot import EIGHT_NAMES, DynamicArm, place_eight
from vqtam.robot.paths.eights import _shapes, _solve


def _step_us(robot: str, seconds: float) -> float:
    # the UR models carry no torque limits: run unlimited, as asked (Puma560/Panda: their own)
    lim = None if robot.startswith("UR") else "auto"
    plant = DynamicArm(robot, settle_time=seconds, torque_limits=lim)
    q0 = plant.read().q
    t0 = time.process_time()
    plant.command(q0 + 0.1)
    return 1e6 * (time.process_time() - t0) / round(seconds / plant.dt)


def _place_ms(robot: str) -> float:
    t0 = time.process_time()
    for k, name in enumerate(EIGHT_NAMES):
        place_eight(robot, name, seed=k)
    return 1e3 * (time.process_time() - t0) / len(EIGHT_NAMES)


def _puma_eight_ms() -> float:
    t0 = time.process_time()
    for name, (desc, pts) in _shapes().items():
        _solve(name, desc, pts, ik=True)  # the analytic IK itself, not the shipped joints
    return 1e3 * (time.process_time() - t0) / len(EIGHT_NAMES)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="0.5 s moves instead of 2 s")
    seconds = 0.5 if ap.parse_args().quick else 2.0
    peer = _step_us("Puma560", seconds)
    peer_eight = _puma_eight_ms()
    print("| what | ratio to the PUMA | ours | PUMA | unit |")
    print("|---|---|---|---|---|")
    for robot in ("Panda", "UR5"):
        us = _step_us(robot, seconds)
        print(f"| DynamicArm {robot}, one 1 kHz step (CPU) | {us / peer:.2f} | {us:.1f} "
              f"| {peer:.1f} | us |")  # fmt: skip
        print(f"| DynamicArm {robot}, simulated s per CPU s | {peer / us:.2f} | {1e3 / us:.0f} "
              f"| {1e3 / peer:.0f} | x real time |")  # fmt: skip
    for robot in ("Panda", "UR5"):
        ms = _place_ms(robot)
        print(f"| place_eight {robot} vs the PUMA's analytic eights (CPU, per eight) "
              f"| {ms / peer_eight:.1f} | {ms:.1f} | {peer_eight:.1f} | ms |")  # fmt: skip
    print(f"\n(moves of {seconds:g} s; numpy {np.__version__})")


if __name__ == "__main__":
    main()
