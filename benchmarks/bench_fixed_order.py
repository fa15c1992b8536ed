"""What the machine-independent numerics cost (issue 20): each fixed-order routine against the
BLAS/LAPACK call it replaced, measured in the same run.

Prints one table in CPU time (``time.process_time``, user + sys), the old call as the peer:

- the quintic: the toolbox's ``jtraj`` (``tt @ coeffs`` in BLAS) against
  :func:`vqtam.robot.paths.quintic.jtraj`, one 300-tick segment of 6 joints;
- the 6 x 6 solve of the dynamic plant: ``np.linalg.solve`` against
  :func:`vqtam.robot.plants.small_solve.solve_small`;
- the dynamic plant's 1 kHz step on its Python path (``kernel=False``: 8 recursive Newton-Euler
  calls and the solve), with each (the compiled move: ``bench_dynamic.py``);
- the manifold projection's principal directions of 40 points in 96 dimensions:
  ``np.linalg.svd`` against :func:`vqtam.som.principal.principal_directions`;
- the four eights: the toolbox's ``ikine_a`` against the shipped joints' checks
  (:func:`vqtam.robot.paths.eights.solve_eight` against ``figure_eights``).

Run: ``PYTHONPATH=src python benchmarks/bench_fixed_order.py``. It never fails on time.
"""

from __future__ import annotations

import time

import numpy as np


def _cpu(fn, repeat: int) -> float:
    fn()  # compile / warm up
    t0 = time.process_time()
    for _ in range(repeat):
        fn()
    return (time.process_time() - t0) / repeat


def _step_us(solve) -> float:
    from vqtam.robot import DynamicPuma
    from vqtam.robot.plants import rigid_body as dyn

    saved = dyn.solve_small
    dyn.solve_small = solve
    try:
        plant = DynamicPuma(payload_kg=2.0, settle_time=0.5)
        plant.kernel = False  # the toolbox path, where the solve is a separate call
        q0 = plant.read().q
        plant.command(q0 + 0.01)
        t0 = time.process_time()
        plant.command(q0 + 0.1)
        return 1e6 * (time.process_time() - t0) / 500
    finally:
        dyn.solve_small = saved


def main() -> None:
    import roboticstoolbox as rtb

    from vqtam.robot.paths.eights import EIGHT_NAMES, _shapes, _solve, solve_eight
    from vqtam.robot.paths.quintic import jtraj
    from vqtam.robot.plants.small_solve import solve_small
    from vqtam.som.principal import principal_directions

    rng = np.random.default_rng(0)
    a, b = rng.uniform(-1, 1, (2, 6))
    t = np.arange(301) * 1e-3
    M = rng.normal(size=(6, 6)) + 6 * np.eye(6)
    v = rng.normal(size=6)
    D = rng.normal(size=(40, 96))
    D -= D.mean(axis=0)
    shapes = _shapes()
    rows = [
        (
            "jtraj, 300 ticks x 6 (us)",
            1e6,
            lambda: rtb.jtraj(a, b, t),
            lambda: jtraj(a, b, t),
            300,
        ),
        ("6 x 6 solve (us)", 1e6, lambda: np.linalg.solve(M, v), lambda: solve_small(M, v), 5000),
        (
            "principal directions 40 x 96 (ms)",
            1e3,
            lambda: np.linalg.svd(D, full_matrices=False),
            lambda: principal_directions(D, 0.01),
            30,
        ),
        (
            "four eights (ms)",
            1e3,
            lambda: [solve_eight(n) for n in EIGHT_NAMES],
            lambda: [_solve(n, *shapes[n]) for n in EIGHT_NAMES],
            5,
        ),
    ]
    print(f"{'what':38s} {'old (BLAS)':>12s} {'fixed order':>12s} {'ratio':>7s}")
    for name, scale, old, new, repeat in rows:
        o, n = scale * _cpu(old, repeat), scale * _cpu(new, repeat)
        print(f"{name:38s} {o:12.2f} {n:12.2f} {n / o:7.2f}")
    o, n = _step_us(np.linalg.solve), _step_us(solve_small)
    print(f"{'DynamicPuma 1 kHz step (us)':38s} {o:12.2f} {n:12.2f} {n / o:7.2f}")


if __name__ == "__main__":
    main()
