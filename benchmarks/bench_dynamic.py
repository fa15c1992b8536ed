"""The dynamic plant's 1 kHz step: the compiled move against the toolbox's C ``rne`` from Python.

:class:`vqtam.robot.DynamicArm` runs each move in one numba call
(:func:`vqtam.robot.plants.move_kernel.simulate_move`); its Python path (``kernel=False``,
:func:`vqtam.robot.plants.rigid_body.toolbox_move`) calls the toolbox's C recursive
Newton-Euler ``n + 2`` times per tick. Both give the same bits
(``tests/test_robot_rne_kernel.py``); this prints what each costs per tick, in CPU time
(``time.process_time``), in the same run, the
ratio first. Rows: E6's PUMA 560 (2 kg payload, friction, computed torque, torque limits), the
PUMA under PD + gravity, the UR5 (standard DH) and the Panda (modified DH, 7 joints).

Run: ``PYTHONPATH=src python benchmarks/bench_dynamic.py``. It never fails on time.
"""

from __future__ import annotations

import os
import time

import numpy as np


def _tick_us(make, kernel: bool, repeat: int = 3) -> float:
    plant = make()
    plant.kernel = kernel
    q0 = plant.read().q.copy()
    plant.command(q0 + 0.01)  # compile / load, and the toolbox's C copy of the links
    best = np.inf
    for k in range(repeat):
        t0 = time.process_time()
        plant.command(q0 + (0.1 if k % 2 == 0 else -0.1))
        best = min(best, time.process_time() - t0)
    return 1e6 * best / round(plant.settle_time / plant.dt)


def main(argv: list[str] | None = None) -> None:
    import argparse

    from vqtam.report.perf_docs import add_update_docs, check_update_docs, publish
    from vqtam.robot import DynamicArm, DynamicPuma

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_update_docs(parser, "dynamic")
    args = parser.parse_args(argv)
    check_update_docs(args)
    start = time.perf_counter()

    rows = [
        ("PUMA 560, computed torque, 2 kg, friction",
         lambda: DynamicPuma(payload_kg=2.0, friction=True, settle_time=0.5)),
        ("PUMA 560, PD + gravity",
         lambda: DynamicPuma(controller="pd_gravity", settle_time=0.5)),
        ("UR5 (standard DH)",  # no torque limits in its model: declined explicitly
         lambda: DynamicArm("UR5", payload_kg=1.0, settle_time=0.5, torque_limits=None)),
        ("Panda (modified DH, 7 joints)", lambda: DynamicArm("Panda", settle_time=0.5)),
    ]  # fmt: skip
    print(f"load average {os.getloadavg()[0]:.2f} (1 min); CPU us per 1 kHz tick, best of 3")
    print(f"{'arm':44s} {'ratio':>7s} {'toolbox (us)':>13s} {'kernel (us)':>12s}")
    table = []
    for name, make in rows:
        old, new = _tick_us(make, False), _tick_us(make, True)
        print(f"{name:44s} {old / new:7.1f} {old:13.1f} {new:12.1f}")
        table.append((name, f"{old / new:.1f}", f"{old:.1f}", f"{new:.1f}"))
    publish(
        args,
        "dynamic",
        "benchmarks/bench_dynamic.py",
        argv,
        table,
        head=("arm", "ratio", "toolbox (us)", "kernel (us)"),
        notes=["CPU us per 1 kHz tick (time.process_time), best of 3 moves"],
        wall_s=time.perf_counter() - start,
        versions={"numpy": np.__version__},
    )


if __name__ == "__main__":
    main()
