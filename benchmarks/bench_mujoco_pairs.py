"""Benchmark: what the self-collision pairs cost MuJoCo's physics step (the PUMA 560).

The MuJoCo scene checks the supervisor's self-collision pairs as explicit ``<pair>`` contacts
(:func:`vqtam.robot.plants.mujoco.geoms.add_self_pairs`). This times ``mujoco.mj_step`` on the
PUMA's model with its pairs and, as the peer in the same run, the same model with the pairs
deleted, without obstacles (the plant then switches contact detection off) and with three.
Gravity is off so the arm stays where it starts (``qn``, no contact). CPU time
(``time.process_time``), best of 5 runs of 2,000 steps. Run:
``PYTHONPATH=src python benchmarks/bench_mujoco_pairs.py``. It never fails on time.
"""

from __future__ import annotations

import os
import time

import numpy as np

OBSTACLES = ["sphere:0.5,0.2,0.6,0.05", "box:0.3,-0.5,0.1,0.6,-0.2,0.4", "floor:z=0.3"]


def _model(pairs: bool, obstacles: list[str]):
    import mujoco

    from vqtam.robot.plants.mujoco.model import puma560_spec

    spec = puma560_spec(obstacles=obstacles)
    if not pairs:
        for p in list(spec.pairs):
            spec.delete(p)
    m = spec.compile()
    if not pairs and not obstacles:  # as the plant does with nothing to watch
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    m.opt.gravity[:] = 0.0
    return m


def _step_us(m, q0: np.ndarray, n: int = 2000, repeats: int = 5) -> float:
    import mujoco

    d = mujoco.MjData(m)
    best = np.inf
    for _ in range(repeats):
        d.qpos[:] = q0
        d.qvel[:] = 0.01
        t = time.process_time()
        for _ in range(n):
            mujoco.mj_step(m, d)
        best = min(best, (time.process_time() - t) / n * 1e6)
    return best


def main() -> None:
    from vqtam.robot.plants.kinematics import puma560

    q0 = np.asarray(puma560().qn, dtype=float)
    print(f"load average {os.getloadavg()[0]:.2f}; CPU us per mj_step, best of 5 x 2000")
    print(f"{'obstacles':>9} | {'with pairs':>14} | {'without (peer)':>14} | ratio")
    for obstacles in ([], OBSTACLES):
        with_p = _model(True, obstacles)
        mine, peer = _step_us(with_p, q0), _step_us(_model(False, obstacles), q0)
        print(
            f"{len(obstacles):>9} | {mine:>7.1f} ({with_p.npair} pairs) | {peer:>14.1f} | "
            f"{mine / peer:.2f}x"
        )


if __name__ == "__main__":
    main()
