"""How many neurons per state the data-sized map needs, on generated eights (not only ours).

For each setting of neurons per training state, memory-2 ``TrajectoryModel``s (the data preset:
sigma0 5, 300 epochs, the lag chosen from the data) are fitted on generated closed curves that
cross themselves (:func:`vqtam.crossing_curve`: Gerono and Lissajous eights, 20 / 40 / 150
states, 2 or 6 dimensions, 40 seeds), each as generated and standardised after a 1:1000
stretch of its dimensions (a ``StandardScaler`` in front, as in a scikit-learn pipeline, which
changes the crossing's angle). A curve is *off its path* when the free rollout of one lap from
its first window leaves the training states by more than 1 % of a dimension's range
anywhere: two branches of a crossing on one neuron make it jump lobes or stand still.

Run: ``PYTHONPATH=src python benchmarks/bench_sizing.py [--update-docs .]`` (about 15 s
on 2 cores). ``--update-docs ROOT`` stores the table as block ``perf:sizing``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np
from joblib import Parallel, delayed
from sklearn.preprocessing import StandardScaler

from vqtam import TrajectoryModel, crossing_curve
from vqtam.report.perf_docs import add_update_docs, check_update_docs, publish

PER_STATE = (2, 3)
SHAPES = ("gerono", "lissajous")
LENGTHS = (20, 40, 150)
SEEDS = range(40)
TOL = 0.01  # of each dimension's range


def curves() -> list[tuple[str, np.ndarray]]:
    """The generated closed curves: (name, states), each as generated and standardised."""
    out = []
    for seed in SEEDS:
        for shape in SHAPES:
            for n in LENGTHS:
                q = crossing_curve(shape, n, n_dims=6 if seed % 2 else 2, random_state=seed)
                stretch = np.linspace(1.0, 1000.0, q.shape[1])
                out.append((f"{shape}-{n}-{seed}", q))
                out.append(
                    (f"{shape}-{n}-{seed}-std", StandardScaler().fit_transform(q * stretch))
                )
    return out


def lap(per_state: int, q: np.ndarray) -> tuple[float, float]:
    """(largest deviation of one lap in fractions of the ranges, fit time in s)."""
    distinct = q[:-1]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = TrajectoryModel(n_neurons=per_state * len(distinct), random_state=0)
        model.fit(q, cyclic=True)
    fit_s = time.perf_counter() - t0
    h = model.n_history_
    path = model.rollout(distinct[:h], len(distinct))
    span = np.ptp(distinct, axis=0)
    moving = span > 0  # a 6-D curve moves two dimensions; the others are constant
    dev = np.abs(path - np.roll(distinct, -h, axis=0))[:, moving] / span[moving]
    return float(np.max(dev)), fit_s


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    add_update_docs(parser, "sizing")
    args = parser.parse_args(argv)
    check_update_docs(args)
    cases = curves()
    t0 = time.perf_counter()
    load0 = os.getloadavg()
    rows = []
    for per in PER_STATE:
        res = Parallel(n_jobs=args.jobs)(delayed(lap)(per, q) for _, q in cases)
        dev = np.array([r[0] for r in res])
        fit = np.array([r[1] for r in res])
        off = [name for (name, _), d in zip(cases, dev, strict=True) if d > TOL]
        rows.append(
            [
                str(per),
                f"{len(off)} of {len(cases)}",
                f"{100 * dev.max():.1f} %",
                f"{1e3 * np.median(fit):.0f} ms",
                ", ".join(off[:4]) + (" ..." if len(off) > 4 else "") if off else "-",
            ]
        )
    head = (
        "neurons per state",
        "curves off their path",
        "worst deviation",
        "fit (median)",
        "first curves off",
    )
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    for line in (head, *rows):
        print("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)).rstrip())
    wall = time.perf_counter() - t0
    print(
        f"wall {wall:.1f} s, load {load0[0]:.2f} at the start, {os.getloadavg()[0]:.2f} at the end"
    )
    publish(
        args,
        "sizing",
        "benchmarks/bench_sizing.py",
        argv,
        rows,
        head=head,
        notes=[
            f"{len(cases)} generated closed curves (Gerono and Lissajous eights of 20/40/150 "
            "states, 2 or 6 dimensions, 40 seeds, each as generated and standardised after a "
            "1:1000 stretch); off its path: one lap leaves the training states by more than "
            f"{100 * TOL:g} % of a dimension's range"
        ],
        wall_s=wall,
        jobs=args.jobs,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
