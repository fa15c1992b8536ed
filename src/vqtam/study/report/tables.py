"""Shared pieces of the study report: the context every section reads, and its tables.

A section is a function ``section(ctx) -> Section`` (or ``None`` when its experiment did not
run); :func:`vqtam.study.report.write.build_sections` calls them in the report's order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...report import Figure, Table
from ..claims import Claim
from . import summary

__all__ = ["Context", "bubble_minus_gaussian", "headline_rows", "pooled", "raw_tables", "table"]

_ANGLE_FIELDS = {
    "nrmse_setpoints": "nrmse_setpoints_deg",
    "nrmse_measured": "nrmse_measured_deg",
    "nrmse_retrieval": "nrmse_retrieval_deg",
    "tracking": "tracking_deg",
    "desired": "desired_deg",
    "retrieved": "retrieved_deg",
    "nrmse_one_step": "nrmse_one_step_deg",
}


@dataclass(frozen=True)
class Context:
    """What a report section reads: the study's result, its claims and figures, the run."""

    result: Any
    claims: list[Claim]
    figs: dict[str, Figure]
    command: str = "vqtam paper"
    timings: dict[str, float] = field(default_factory=dict)


def headline_rows(claims: list[Claim]) -> list[dict]:
    """(claim, the paper says, measured, verdict, stability, holds under) rows."""
    from ..claims.stability import stability_text

    return [
        {
            "claim": c.id,
            "the paper says": c.statement,
            "measured": c.measured,
            "verdict": f"{c.verdict}: {c.reading}" if c.reading else c.verdict,
            "stability": stability_text(c.stability or None) or "not measured",
            "holds under": c.protocol,
        }
        for c in claims
    ]


def raw_tables(result: Any) -> list[Table]:
    """Every per-run record as a data table, angles in degrees (``_deg``)."""
    out = []
    for name, records in result.tables.items():
        rows = []
        for r in records:
            row = {}
            for k, v in r.items():
                if k in _ANGLE_FIELDS:
                    row[_ANGLE_FIELDS[k]] = float(np.rad2deg(v))
                else:
                    row[k] = v
            rows.append(row)
        if rows:
            out.append(
                Table(f"runs_{name}", rows, caption=f"Per-run records of {name}", show=False)
            )
    return out


def table(name: str, rows: list, caption: str = "", **kw: Any):
    """A :class:`Table`, or a line saying it is empty in this run (a table needs rows)."""
    if rows:
        return Table(name, rows, caption=caption, **kw)
    return f"({caption or name}: no rows in this run.)"


def bubble_minus_gaussian(records, value: str = "nrmse_setpoints") -> list[dict]:
    """Paired bubble - Gaussian per epoch count present for both (Holm across them)."""
    both = {r["epochs"] for r in records if r["neighborhood"] == "bubble"} & {
        r["epochs"] for r in records if r["neighborhood"] == "gaussian"
    }
    return summary.paired_rows(
        records, "neighborhood", "bubble", "gaussian", "epochs", sorted(both), value
    )


def pooled(rows):
    return [r for r in rows if r["eight"] == "all"]
