"""The dense-eight numbers the docs quote: ``docs/dense_numbers.json`` and its blocks.

``examples/sim_dense_eight.py ... --update-docs .`` measures the dense eights at 1 kHz on the
dynamic PUMA, stores every row of its tables under one *run* name (``--docs-run``, default
``default``) in the numbers file, and rewrites the ``dense:*`` blocks (the generic mechanism,
:mod:`vqtam.report.docs_blocks`). Blocks:

- ``dense:RUN.TABLE``: table ``TABLE`` (``main``, ``memory``, ``options``) of run ``RUN``,
  the example's own rows (:data:`HEADER`, :func:`format_row`);
- ``dense:RUN.summary``: per model and mode over the main table, how many runs complete both
  laps and their ranges (over the eights and paths), as a list;
- ``dense:RUN.run``: the command, the settings and the machine the times were taken on.

Errors, delays, stops and via states are deterministic (seeded models, deterministic
simulation) and checked against a fresh run by ``tests/test_docs_numbers.py`` (slow); the
fit and wall times and the real-time factor are the machine's, rendered with its record.
"""

from __future__ import annotations

import math

__all__ = ["BLOCK_NAMES", "DETERMINISTIC", "HEADER", "format_row", "render"]

#: The blocks rendered here (``dense:RUN.TABLE``).
BLOCK_NAMES = ("dense:*",)
#: The columns of a row that a fresh run at the same commit reproduces exactly.
DETERMINISTIC = (
    "eight",
    "path",
    "mode",
    "model",
    "memory",
    "states",
    "nrmse",
    "delay",
    "maxdev",
    "order",
    "round",
    "stop",
)

HEADER = (
    "| eight | path | mode | model | memory | states | NRMSE (deg) | delay (ms) | max dev (deg) "
    "| in order | stop | fit (s) | wall (s) | x real time |"
)


def _finite(v) -> bool:
    return v is not None and math.isfinite(float(v))


def format_row(r: dict) -> str:
    """One Markdown row of :data:`HEADER` from a row of the example (NaN or ``None``: -)."""
    order = f"{r['order']} {'round' if r['round'] else 'NOT round'}"
    if _finite(r["nrmse"]):
        err = f"{r['nrmse']:.3f} | {r['delay']:+.0f} | {r['maxdev']:.2f}"
    else:
        err = "- | - | -"
    rt = f"{r['rt']:.1f}" if _finite(r["rt"]) else "-"
    return (
        f"| {r['eight']} | {r['path']} | {r['mode']} | {r['model']} | {r['memory']} | "
        f"{r['states']} | {err} | {order} | {r['stop']} | {r['fit']:.1f} | {r['wall']:.2f} | "
        f"{rt} |"
    )


def _table(rows: list[dict]) -> str:
    lines = [HEADER, "|" + "---|" * (HEADER.count("|") - 1), *map(format_row, rows)]
    return "\n".join(lines)


def _range(values: list[float], fmt: str = ".3f") -> str:
    ok = [v for v in values if _finite(v)]
    if not ok:
        return "-"
    lo, hi = min(ok), max(ok)
    return f"{lo:{fmt}}" if f"{lo:{fmt}}" == f"{hi:{fmt}}" else f"{lo:{fmt}}-{hi:{fmt}}"


def _summary(rows: list[dict]) -> str:
    """Per model and mode over the main table: how many runs complete both laps, and their
    NRMSE, largest deviation and real-time factor; the largest delay of those runs."""
    lines = []
    models = list(dict.fromkeys(r["model"] for r in rows))
    for model in models:
        cells = []
        for mode, how in (("per_step", "per tick"), ("via_points", "via points")):
            sel = [r for r in rows if r["model"] == model and r["mode"] == mode]
            if not sel:
                continue
            done = [r for r in sel if r["round"] and r["stop"] == "completed"]
            text = f"{how} {len(done)} of {len(sel)} complete both laps"
            if done:
                text += (
                    f" (NRMSE {_range([r['nrmse'] for r in done])} deg, max dev <= "
                    f"{max(r['maxdev'] for r in done):.2f} deg, "
                    f"{_range([r['rt'] for r in done], '.1f')}x real time)"
                )
            cells.append(text)
        lines.append(f"- `{model}`: " + "; ".join(cells))
    done = [r for r in rows if r["round"] and r["stop"] == "completed" and _finite(r["delay"])]
    if done:
        worst = max(abs(r["delay"]) for r in done)
        lines.append(
            f"- best constant delay of every run that completed both laps: within +-{worst:.0f} ms"
        )
    return "\n".join(lines)


def _run(run: dict) -> str:
    from ...report.docs_blocks import machine_text

    t = run["timings"]
    s = ", ".join(f"{k} {v}" for k, v in sorted(run["settings"].items()))
    return (
        f"`{run['command']}`: {sum(len(v) for v in run['tables'].values())} runs in "
        f"{t['total_s']:.0f} s wall time on {machine_text(t)}, {t['date']}; settings: {s}."
    )


def _parts(run: dict) -> dict:
    tables = run["tables"]
    parts = {table: (lambda rows=rows: _table(rows)) for table, rows in tables.items()}
    parts["summary"] = lambda: _summary(tables.get("main", []))
    parts["run"] = lambda: _run(run)
    return parts


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``dense:RUN.TABLE`` (``TABLE``: a table, ``summary`` or ``run``)."""
    from ...report.docs_blocks import render_entry

    return render_entry(
        name,
        numbers.get("runs", {}),
        _parts,
        lambda run_name, run: (
            f"Generated from `docs/dense_numbers.json` (run `{run_name}`); rewrite with "
            f"`{run['command']}`."
        ),
        key="run",
        part="table",
        pattern="dense:RUN.TABLE",
        last_dot=True,
    )
