"""Summary tables of the study: mean and 95% confidence interval over seeds, in degrees.

This is the display edge: the records of :mod:`vqtam.study.experiments.paper` hold radians, the
rows
returned here hold degrees (names ending in ``_deg``) and percentages (``_pct``). Every
statistic is over the runs of a group: the seeds of each eight pooled over the four eights
unless the row names an eight (``eight = "all"`` marks the pooled rows).

CI: half-width of the two-sided 95% Student-t interval of the mean (:func:`mean_ci`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ..stats import holm_signs, mean_ci, paired_differences

__all__ = [
    "NRMSE_FIELDS",
    "e2_rows",
    "e3_rows",
    "e4_rows",
    "e5_rows",
    "e6_robot_rows",
    "e6_tracking_rows",
    "e6_training_rows",
    "e7_rows",
    "paired_rows",
    "spacing_fraction",
    "summarize",
]

#: NRMSE fields of a record (radians) and their display names (degrees).
NRMSE_FIELDS = {
    "nrmse_setpoints": "nrmse_setpoints_deg",
    "nrmse_measured": "nrmse_measured_deg",
    "nrmse_retrieval": "nrmse_retrieval_deg",
}


def _groups(records: Iterable[dict], by: Sequence[str]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in records:
        out.setdefault(tuple(r[k] for k in by), []).append(r)
    return out


def summarize(
    records: Iterable[dict],
    by: Sequence[str],
    *,
    nrmse: Sequence[str] = ("nrmse_setpoints", "nrmse_measured"),
    pooled: bool = True,
    extra: dict[str, Any] | None = None,
) -> list[dict]:
    """One row per group: n, the NRMSEs (mean, CI, deg) and the share of whole eights.

    Parameters
    ----------
    records : iterable of dict
    by : sequence of str
        Grouping fields (not ``eight``: rows are made per eight and, with ``pooled``, over
        all four).
    nrmse : sequence of str
        NRMSE fields to summarise (radians in, degrees out).
    pooled : bool
        Also rows with ``eight = "all"`` (first, for each group).
    extra : dict, optional
        Constant fields added to every row.

    Returns
    -------
    list of dict
        ``eight``, the ``by`` fields, ``n``, ``<field>_deg`` and ``<field>_ci95_deg`` for each
        NRMSE, ``whole_eight_pct`` (runs that reproduce all 7 states in order),
        ``in_order_mean`` (states in order, of 7), ``between_states_pct`` (setpoints that
        are blends of states, when the records have it).
    """
    records = list(records)
    rows = []
    by = list(by)
    for key, group in _groups(records, by).items():
        subsets = [("all", group)] if pooled else []
        subsets += list(_groups(group, ["eight"]).items())
        for eight, recs in subsets:
            eight = eight if isinstance(eight, str) else eight[0]
            row: dict[str, Any] = {"eight": eight, **dict(zip(by, key, strict=True))}
            row["n"] = len(recs)
            for f in nrmse:
                m, h, _ = mean_ci([r[f] for r in recs])
                row[NRMSE_FIELDS[f]] = float(np.rad2deg(m))
                row[NRMSE_FIELDS[f].replace("_deg", "_ci95_deg")] = float(np.rad2deg(h))
            row["whole_eight_pct"] = 100.0 * float(np.mean([r["whole_eight"] for r in recs]))
            row["in_order_mean"] = float(np.mean([r["in_order"] for r in recs]))
            if "between_states" in recs[0]:
                # NaN for a run that made no step; NaN (no warning) if none made one
                b = np.array([r["between_states"] for r in recs], dtype=float)
                b = b[np.isfinite(b)]
                row["between_states_pct"] = 100.0 * float(b.mean()) if b.size else np.nan
            if extra:
                row.update(extra)
            rows.append(row)
    return rows


def paired_rows(
    records: Sequence[dict],
    field: str,
    a: Any,
    b: Any,
    over: str,
    levels: Sequence[Any],
    value: str = "nrmse_setpoints",
    where: dict | None = None,
) -> list[dict]:
    """Paired differences value(a) - value(b) per level of ``over`` (deg, mean and CI).

    Significance: a paired t-test per level, Holm-corrected across the ``levels`` given
    (family-wise 5 %).

    Returns
    -------
    list of dict
        ``over``, ``n_pairs``, ``diff_deg``, ``diff_ci95_deg``, ``lower_deg``, ``upper_deg``,
        ``p`` (uncorrected), ``sign_holm`` (-1: a significantly lower after Holm, +1: b
        lower, 0: neither) and ``significant_holm`` ("a lower", "b lower" or "no").
    """
    by_level: dict[Any, list[dict]] = {}
    for r in records:  # one pass, then each level's records (the same pairs as a filter)
        by_level.setdefault(r.get(over), []).append(r)
    diffs = [
        paired_differences(by_level.get(lv, []), field, a, b, value, where=where) for lv in levels
    ]
    rows = []
    for level, d, (m, h, p, sign) in zip(levels, diffs, holm_signs(diffs), strict=True):
        m, h = float(np.rad2deg(m)), float(np.rad2deg(h))
        rows.append(
            {
                over: level,
                "n_pairs": len(d),
                "diff_deg": m,
                "diff_ci95_deg": h,
                "lower_deg": m - h,
                "upper_deg": m + h,
                "p": p,
                "sign_holm": sign,
                "significant_holm": {-1: f"{a} lower", 1: f"{b} lower"}.get(sign, "no"),
            }
        )
    return rows


def spacing_fraction(variance_deg2: float, spacing_deg: float) -> float:
    """Noise std as a fraction of the smallest distance between two states (dimensionless)."""
    return float(np.sqrt(variance_deg2)) / spacing_deg


def e2_rows(tables: dict, table: str = "E2") -> list[dict]:
    """E1/E2: per memory order (``table="E2_each_pass"``: the crossing recorded at each pass)."""
    return summarize(tables[table], ["memory"], nrmse=("nrmse_setpoints", "nrmse_measured"))


def e3_rows(tables: dict, table: str = "E3") -> list[dict]:
    """E3: per method and noise variance (deg^2); ``table`` picks the reading.

    The one-step reading has no measured joints: its rows give the retrieval NRMSE instead.
    """
    recs = tables[table]
    second = "nrmse_measured" if not recs or "nrmse_measured" in recs[0] else "nrmse_retrieval"
    return summarize(recs, ["method", "variance_deg2"], nrmse=("nrmse_setpoints", second))


def e4_rows(tables: dict) -> list[dict]:
    """E4: per neighbourhood and epoch count."""
    return summarize(tables["E4"], ["neighborhood", "epochs", "n_iter"])


def e5_rows(tables: dict) -> list[dict]:
    """E5: retrieved base-joint angle per neighbourhood, epochs, eight and step (deg)."""
    rows = []
    for (nbh, epochs, eight, step), recs in _groups(
        tables["E5"], ["neighborhood", "epochs", "eight", "step"]
    ).items():
        m, h, n = mean_ci([r["retrieved"] for r in recs])
        rows.append(
            {
                "eight": eight,
                "neighborhood": nbh,
                "epochs": epochs,
                "step": step,
                "n": n,
                "desired_deg": float(np.rad2deg(recs[0]["desired"])),
                "retrieved_deg": float(np.rad2deg(m)),
                "retrieved_ci95_deg": float(np.rad2deg(h)),
                "abs_error_deg": float(
                    np.rad2deg(np.mean([abs(r["retrieved"] - r["desired"]) for r in recs]))
                ),
            }
        )
    return rows


_ROBUST = ("nrmse_setpoints", "nrmse_measured", "nrmse_retrieval")


def e6_robot_rows(tables: dict) -> list[dict]:
    """E6, dynamic PUMA: per robot condition (pooled over eights only)."""
    rows = summarize(tables["E6_robot"], ["condition", "in_rule"], nrmse=_ROBUST)
    for row, recs in zip(
        [r for r in rows if r["eight"] == "all"],
        _groups(tables["E6_robot"], ["condition", "in_rule"]).values(),
        strict=True,
    ):
        row["tracking_deg"] = float(np.rad2deg(np.mean([r["tracking"] for r in recs])))
    return [r for r in rows if r["eight"] == "all"]


def e6_tracking_rows(tables: dict) -> list[dict]:
    """E6, kinematic PUMA: per tracking-noise level (pooled over eights only)."""
    rows = summarize(tables["E6_tracking"], ["tracking_std_deg", "in_rule"], nrmse=_ROBUST)
    return [r for r in rows if r["eight"] == "all"]


def e6_training_rows(tables: dict) -> list[dict]:
    """E6, training parameters one at a time (pooled over eights only)."""
    rows = summarize(
        tables["E6_training"], ["parameter", "value", "paper_value", "in_rule"], nrmse=_ROBUST
    )
    return [r for r in rows if r["eight"] == "all"]


def e7_rows(tables: dict) -> list[dict]:
    """E7: per method, the median training time (ms), time per step (us) and learned bytes."""
    rows = []
    for (method,), recs in _groups(tables["E7"], ["method"]).items():
        rows.append(
            {
                "method": method,
                "n_training_parameters": recs[0]["n_training_parameters"],
                "fit_ms_median": 1e3 * float(np.median([r["fit_s"] for r in recs])),
                "step_us_median": 1e6 * float(np.nanmedian([r["step_s"] for r in recs])),
                "learned_bytes": int(np.median([r["learned_bytes"] for r in recs])),
                "n_runs": len(recs),
            }
        )
    return rows
