"""The LASA numbers the docs quote: ``docs/lfd_numbers.json`` and its blocks.

``vqtam bench-lfd --update-docs .`` runs the benchmark, turns its result into a numbers file
(:func:`numbers_of_result`: every shape's measures per method, full precision, the times apart)
and rewrites the ``lfd:*`` blocks of the docs (the generic mechanism,
:mod:`vqtam.report.docs_blocks`). Blocks (:data:`BLOCK_NAMES`):

- ``lfd:headline``: per method, mean ± standard deviation (median) over the shapes of NRMSE,
  DTW and final-point error (mm), how many shapes reached the target (≤ 5 mm) and within 1 mm,
  on how many shapes it has the lowest NRMSE; a method whose NRMSE exceeds
  :data:`DIVERGED_MM` on some shape is shown as "diverges on SHAPE (median)" (its mean is
  meaningless);
- ``lfd:run``: the command, shapes, methods, wall time, worker processes and the machine.

The measures are deterministic (seeded): ``tests/test_docs_numbers.py`` (slow) reruns two shapes
and compares them with the file. The times are the machine's: rendered with its record, never
compared.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..report.docs_blocks import machine_record
from .bench import ARRIVED_MM, REACHED_MM, LfdProtocol, LfdResult, ShapeResult
from .methods import METHODS
from .metrics import METRICS

__all__ = ["BLOCK_NAMES", "DIVERGED_MM", "numbers_of_result", "render", "result_of_numbers"]

#: A reproduction whose NRMSE exceeds this (mm; the LASA canvas is about 100 mm wide) diverged.
DIVERGED_MM = 1e3
#: The blocks rendered here.
BLOCK_NAMES = ("lfd:headline", "lfd:run")


def numbers_of_result(result: LfdResult, command: str) -> dict:
    """The docs' numbers of one benchmark run (JSON-compatible; NaN as ``None``).

    Parameters
    ----------
    result : LfdResult
    command : str
        The command line that produced it.
    """

    def num(v: Any) -> float | None:
        return float(v) if v is not None and math.isfinite(float(v)) else None

    return {
        "command": command,
        "protocol": dict(vars(result.protocol)),
        "shapes": list(result.shapes),
        "methods": list(result.methods),
        "skipped": dict(result.skipped),
        "per_shape": {
            s.name: {
                m: {k: num(s.metrics[m].get(k)) for k in METRICS}
                | ({"error": s.metrics[m]["error"]} if s.metrics[m].get("error") else {})
                for m in result.methods
            }
            for s in result.per_shape
        },
        "timings": {
            "wall_s": float(result.wall_s),
            "n_jobs": int(result.n_jobs),
            "ms_per_shape": {
                m: num(
                    np.nanmean(result.values(m, "fit_s") + result.values(m, "reproduce_s")) * 1e3
                )
                for m in result.methods
            },
            **machine_record(),
        },
    }


def result_of_numbers(numbers: dict) -> LfdResult:
    """An :class:`LfdResult` holding the numbers file's measures (no trajectories, no times)."""
    per_shape = []
    for name in numbers["shapes"]:
        metrics = {}
        for m in numbers["methods"]:
            row = numbers["per_shape"][name][m]
            metrics[m] = {k: np.nan if row[k] is None else row[k] for k in METRICS}
            metrics[m] |= {"fit_s": np.nan, "reproduce_s": np.nan}
        per_shape.append(ShapeResult(name=name, train=[], test=np.empty((0, 2)), metrics=metrics))
    return LfdResult(
        protocol=LfdProtocol(**numbers["protocol"]),
        shapes=list(numbers["shapes"]),
        methods=list(numbers["methods"]),
        skipped=dict(numbers["skipped"]),
        per_shape=per_shape,
        wall_s=float("nan"),
        n_jobs=0,
    )


def _stat(v: np.ndarray) -> tuple[float, float, float]:
    ok = v[np.isfinite(v)]
    if not ok.size:
        return (math.nan,) * 3
    std = float(ok.std(ddof=1)) if ok.size > 1 else math.nan
    return float(ok.mean()), std, float(np.median(ok))


def _f(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.2f}"


def _headline(n: dict) -> str:
    result = result_of_numbers(n)
    best = result.best_counts("nrmse")
    cols = {m: {k: result.values(m, k) for k in METRICS} for m in result.methods}
    means = {k: {m: _stat(cols[m][k])[0] for m in result.methods} for k in METRICS}
    diverged = {
        m: [s for s, v in zip(result.shapes, cols[m]["nrmse"], strict=True) if v > DIVERGED_MM]
        for m in result.methods
    }
    top = {k: min((v for v in means[k].values() if math.isfinite(v)), default=None) for k in means}
    rows = [
        "| method | family | NRMSE | DTW per state | final-point error | reached target "
        f"(≤ {REACHED_MM:g} mm) | within {ARRIVED_MM:g} mm | best NRMSE on |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in result.methods:
        method = METHODS[m]()
        cells = []
        for k in METRICS:
            mean, std, med = _stat(cols[m][k])
            if diverged[m]:
                text = (
                    f"diverges on {', '.join(diverged[m])} ({_f(med)})"
                    if k == "nrmse"
                    else f"({_f(med)})"
                )
            else:
                text = f"{_f(mean)} ± {_f(std)} ({_f(med)})"
                if top[k] is not None and mean == top[k]:
                    text = f"**{text}**"
            cells.append(text)
        final = cols[m]["final"]
        reached = f"{int(np.sum(final <= REACHED_MM))}/{len(final)}"
        arrived = f"{int(np.sum(final <= ARRIVED_MM))}/{len(final)}"
        b = str(best[m])
        if best[m] == max(best.values()):
            b = f"**{b}**"
        rows.append(
            f"| {method.label} | {method.family} | {' | '.join(cells)} | {reached} | "
            f"{arrived} | {b} |"
        )
    return "\n".join(rows) + "\n\n" + _source(n)


def _run(n: dict) -> str:
    t = n["timings"]
    load = t.get("load_average")
    load = "/".join(f"{x:g}" for x in load) if load else "not recorded"
    skipped = f"; skipped: {', '.join(n['skipped'])}" if n["skipped"] else ""
    return (
        f"`{n['command']}`: {len(n['shapes'])} shapes x {len(n['methods'])} methods, seed "
        f"{n['protocol']['seed']}{skipped}; the experiment took {t['wall_s']:.1f} s wall time "
        f"({t['n_jobs']} worker processes) on {t['cpus']} CPUs ({t['processor']}), load "
        f"average {load} (1/5/15 min), {t['date']}.\n\n" + _source(n)
    )


def _source(n: dict) -> str:
    return (
        "*Generated from `docs/lfd_numbers.json`; rewrite with "
        "`vqtam bench-lfd --update-docs .`.*\n"
    )


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``name`` (one of :data:`BLOCK_NAMES`)."""
    if name == "lfd:headline":
        return _headline(numbers)
    if name == "lfd:run":
        return _run(numbers)
    raise ValueError(f"block must be one of {list(BLOCK_NAMES)}, got {name!r}")
