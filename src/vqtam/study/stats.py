"""Summary statistics over seeds: mean, 95% CI (Student t), paired t-tests, Holm correction;
E1r's runs counted per cell of its noise grid."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import lru_cache
from typing import Any

import numpy as np
from scipy import stats as _stats

__all__ = [
    "group_summary",
    "holm",
    "holm_signs",
    "mean_ci",
    "noise_ratio_cells",
    "paired_differences",
    "paired_p",
]


def mean_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """Mean and the half-width of its two-sided confidence interval.

    Parameters
    ----------
    values : sequence of float
        One value per seed (NaN values are ignored).
    level : float, default=0.95

    Returns
    -------
    mean, half_width, n
        ``half_width`` is t_{(1+level)/2, n-1} s / sqrt(n); 0 for a single value.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return float("nan"), float("nan"), 0
    mean = float(v.mean())
    if n == 1:
        return mean, 0.0, 1
    sem = float(v.std(ddof=1)) / np.sqrt(n)
    return mean, float(_t_quantile(0.5 + level / 2.0, n - 1) * sem), n


@lru_cache(maxsize=256)
def _t_quantile(q: float, dof: int) -> float:
    """Student t quantile (cached: the bootstrap of the verdicts asks for the same few)."""
    return float(_stats.t.ppf(q, dof))


def group_summary(
    records: Iterable[dict], by: Sequence[str], value: str, level: float = 0.95
) -> list[dict]:
    """Mean and CI of ``value`` for every combination of the ``by`` keys, in first-seen order.

    Returns
    -------
    list of dict
        The ``by`` keys, then ``mean``, ``ci95`` (half-width), ``n``, ``min``, ``max``.
    """
    groups: dict[tuple, list[float]] = {}
    for r in records:
        groups.setdefault(tuple(r[k] for k in by), []).append(float(r[value]))
    out = []
    for key, vals in groups.items():
        mean, half, n = mean_ci(vals, level)
        row = dict(zip(by, key, strict=True))
        row.update(mean=mean, ci95=half, n=n, min=float(np.min(vals)), max=float(np.max(vals)))
        out.append(row)
    return out


def paired_differences(
    records: Iterable[dict],
    field: str,
    a: Any,
    b: Any,
    value: str,
    pair_by: Sequence[str] = ("eight", "seed"),
    where: dict | None = None,
) -> np.ndarray:
    """Paired differences value(a) - value(b) over the runs that share ``pair_by``.

    Parameters
    ----------
    records : iterable of dict
    field : str
        The field that tells the two conditions apart (e.g. ``"method"``).
    a, b
        Its two values.
    value : str
        The measured field.
    pair_by : sequence of str
        Fields that identify one run (default eight and seed: the same teaching, training
        seed and noise for both conditions).
    where : dict, optional
        Only records whose fields equal these values.

    Returns
    -------
    ndarray, shape (n_pairs,)
        In first-seen order of the pairs; runs present for only one condition are dropped.
    """
    where = list((where or {}).items())
    va: dict[tuple, float] = {}
    vb: dict[tuple, float] = {}
    for r in records:
        f = r[field]
        if f != a and f != b:  # the cheap test first: most records are of other conditions
            continue
        if where and any(r.get(k) != v for k, v in where):
            continue
        key = tuple(r[k] for k in pair_by)
        if f == a:
            va[key] = float(r[value])
        else:
            vb[key] = float(r[value])
    return np.array([va[k] - vb[k] for k in va if k in vb], dtype=float)


def paired_p(differences: Sequence[float]) -> float:
    """Two-sided p-value of the one-sample t-test of mean 0 (paired differences).

    NaN values are ignored. Fewer than 2 values: 1. Zero spread: 0 if the mean is not 0
    (a difference that every pair shows exactly), else 1.
    """
    d = np.asarray(differences, dtype=float)
    d = d[np.isfinite(d)]
    if len(d) < 2:
        return 1.0
    if float(d.std(ddof=1)) == 0.0:
        return 0.0 if float(d.mean()) != 0.0 else 1.0
    import warnings

    with warnings.catch_warnings():  # nearly identical differences: the p-value is still right
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(_stats.ttest_1samp(d, 0.0).pvalue)


def holm(p_values: Sequence[float], alpha: float = 0.05) -> np.ndarray:
    """Holm's step-down correction: which hypotheses are rejected at family-wise ``alpha``.

    Parameters
    ----------
    p_values : sequence of float, shape (m,)
        One p-value per level of a grid (the family).
    alpha : float, default=0.05

    Returns
    -------
    ndarray of bool, shape (m,)
        ``True`` where the p-value is significant after the correction: sorted ascending,
        p_(k) <= alpha / (m - k) for every k up to it (k = 0 .. m-1).
    """
    p = np.asarray(p_values, dtype=float)
    m = len(p)
    out = np.zeros(m, dtype=bool)
    for k, i in enumerate(np.argsort(p, kind="stable")):
        if not p[i] <= alpha / (m - k):
            break
        out[i] = True
    return out


def holm_signs(
    differences: Sequence[Sequence[float]], alpha: float = 0.05
) -> list[tuple[float, float, float, int]]:
    """Per level of a grid: (mean, 95 % CI half-width, p, sign) with Holm over the grid.

    ``sign`` is -1 where the mean difference is significantly below 0 after Holm's
    correction across all the levels given, +1 significantly above, 0 otherwise.
    """
    rows = [(*mean_ci(d)[:2], paired_p(d)) for d in differences]
    sig = holm([r[2] for r in rows], alpha) if rows else np.zeros(0, dtype=bool)
    return [(m, h, p, int(np.sign(m)) if s else 0) for (m, h, p), s in zip(rows, sig, strict=True)]


def noise_ratio_cells(records: list[dict]) -> list[dict[str, Any]]:
    """Per (teaching, tracking) cell of E1r's grid: runs, runs in sequence, their share, the
    ratio.

    Parameters
    ----------
    records : list of dict
        E1r's records (:mod:`vqtam.study.experiments.e1_noise_ratio`): ``teaching_std_deg``,
        ``tracking_std_deg``, ``in_sequence``.

    Returns
    -------
    list of dict
        One per cell, teaching noise then tracking noise ascending: ``teaching_std_deg``,
        ``tracking_std_deg``, ``ratio`` (teaching / tracking; inf at zero tracking noise),
        ``runs``, ``in_sequence`` (count), ``share`` (NaN without runs).
    """
    out = []
    teach = sorted({r["teaching_std_deg"] for r in records})
    track = sorted({r["tracking_std_deg"] for r in records})
    for a in teach:
        for b in track:
            rs = [r for r in records if r["teaching_std_deg"] == a and r["tracking_std_deg"] == b]
            k = sum(r["in_sequence"] for r in rs)
            out.append(
                {
                    "teaching_std_deg": a,
                    "tracking_std_deg": b,
                    "ratio": a / b if b > 0 else float("inf"),
                    "runs": len(rs),
                    "in_sequence": int(k),
                    "share": k / len(rs) if rs else float("nan"),
                }
            )
    return out
