"""Helpers the claims share: degrees, pooled curves, tolerances, Holm-corrected level counts."""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from ..stats import mean_ci

__all__ = [
    "deg",
    "fmt",
    "levels_by_sign",
    "mci",
    "pooled_curve",
    "share_range",
    "smallest_spacing_deg",
    "tolerance",
]


def deg(x: float) -> float:
    """Radians to degrees, as a float."""
    return float(np.rad2deg(x))


def mci(values) -> tuple[float, float]:
    """Mean and 95 % CI half-width of radian values, in degrees."""
    m, h, _ = mean_ci(list(values))
    return deg(m), deg(h)


def fmt(m: float, h: float) -> str:
    """``"m ± h deg"`` with two decimals."""
    return f"{m:.2f} ± {h:.2f} deg"


def pooled_curve(records, field_name, levels, value="nrmse_setpoints", **where):
    """Per level: (mean deg, CI deg, share of whole eights) pooled over eights and seeds."""
    out = []
    for level in levels:
        recs = [
            r
            for r in records
            if r[field_name] == level and all(r[k] == v for k, v in where.items())
        ]
        m, h = mci(r[value] for r in recs)
        out.append((m, h, float(np.mean([r["whole_eight"] for r in recs])) if recs else 0.0))
    return out


def share_range(shares: dict) -> str:
    """``"95%"`` or ``"90%-100%"``: the range of a dict of shares."""
    lo, hi = min(shares.values()), max(shares.values())
    return f"{lo:.0%}" if lo == hi else f"{lo:.0%}-{hi:.0%}"


def tolerance(curve, levels, reliable: float) -> float:
    """Largest level up to which every level reproduces the eight reliably (-1: none)."""
    tol = -1.0
    for (_, _, share), level in zip(curve, levels, strict=True):
        if share < reliable:
            break
        tol = level
    return tol


@lru_cache(maxsize=1)
def smallest_spacing_deg() -> float:
    """The smallest distance between two distinct states over the four eights, degrees."""
    from ...robot import figure_eights

    out = []
    for e in figure_eights():
        c = np.asarray(e.joints)[list(e.distinct_states)]
        d = np.linalg.norm(c[:, None] - c[None], axis=2)
        out.append(deg(d[d > 0].min()))
    return min(out)


def levels_by_sign(
    records: Sequence[dict],
    field: str,
    a: Any,
    b: Any,
    over: str,
    levels: Sequence[Any],
    value: str = "nrmse_setpoints",
    where: dict | None = None,
) -> list[dict]:
    """Paired a - b per level of ``over``, Holm-corrected across ``levels`` (degrees).

    Returns
    -------
    list of dict
        ``level``, ``diff_deg``, ``ci95_deg``, ``p`` (paired t-test, uncorrected) and
        ``sign`` (-1: a significantly lower after Holm, +1: higher, 0: neither).
    """
    from ..report.summary import paired_rows

    return [
        {
            "level": r[over],
            "diff_deg": r["diff_deg"],
            "ci95_deg": r["diff_ci95_deg"],
            "p": r["p"],
            "sign": r["sign_holm"],
        }
        for r in paired_rows(records, field, a, b, over, levels, value, where)
    ]
