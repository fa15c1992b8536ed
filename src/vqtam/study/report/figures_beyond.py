"""Figures of the study's own experiments beyond the paper: E8 (stretch) and E9 (recovery).

:func:`e8_figure` and :func:`e9_figure` take the experiment's tidy records and return a
``matplotlib.figure.Figure``, drawn as the paper's figures are
(:mod:`vqtam.study.report.figure_style`); angles in degrees. :func:`e8_from_result` and
:func:`e9_from_result` draw them from a :class:`~vqtam.study.runner.run.StudyResult` for the
report (a note when the run has no records).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..experiments.e8_stretch import smallest_memories
from ..experiments.e9_recovery import _LABELS, summarize_e9
from .figure_style import _figure, _styled, no_records_figure

__all__ = ["e8_figure", "e8_from_result", "e9_figure", "e9_from_result"]

_E9_COLORS = {"VQTAM": "#1f77b4", "VQTAM llm": "#9467bd", "LookupTable": "#d62728"}


def e8_from_result(result: Any):
    """The E8 figure of a :class:`~vqtam.study.runner.run.StudyResult` (a note if it has no E8)."""
    records = result.tables.get("E8") or []
    once = [r for r in records if r.get("protocol", "once") == "once"]
    return e8_figure(once) if once else no_records_figure("E8")


def e9_from_result(result: Any):
    """The E9 figure of a :class:`~vqtam.study.runner.run.StudyResult` (a note if it has no E9)."""
    records = result.tables.get("E9") or []
    return (
        e9_figure(records, result.settings.e9.rule_max_deg) if records else no_records_figure("E9")
    )


def e8_figure(records: list[dict[str, Any]]):
    """Left: runs in order against memory, one colour per stretch length (VQTAM solid, the
    look-up table dotted). Right: the smallest memory against the stretch length, for the order
    and for the order within the tolerance, with the prediction L + 1."""

    @_styled
    def draw():
        fig = _figure((7.2, 3.0))
        ax, ax2 = fig.subplots(1, 2)
        stretches = sorted({r["stretch"] for r in records})
        for i, L in enumerate(stretches):
            color = f"C{i % 10}"
            for method, style, lw in (("VQTAM", "-o", 1.6), ("LookupTable", ":x", 1.0)):
                rs = [r for r in records if r["stretch"] == L and r["method"] == method]
                mems = sorted({r["memory"] for r in rs})
                share = [
                    100.0 * np.mean([r["in_order"] for r in rs if r["memory"] == m]) for m in mems
                ]
                label = f"L = {L} (prediction {L + 1})" if method == "VQTAM" else None
                ax.plot(mems, share, style, color=color, ms=4, lw=lw, label=label)
        ax.plot([], [], "k-o", ms=4, label="VQTAM")
        ax.plot([], [], "k:x", ms=4, label="look-up table")
        ax.set_xlabel("memory order n_theta")
        ax.set_ylabel("runs in the trajectory's order (%)")
        ax.set_xticks(range(1, max(r["memory"] for r in records) + 1))
        ax.set_ylim(-5, 105)
        ax.set_title("closed loop, two periods", fontsize=8)
        ax.legend(fontsize=7, frameon=False, loc="lower right")
        ax.grid(alpha=0.3)
        rng = np.random.default_rng(0)
        for criterion, marker, dx, label in (
            ("in_order", "o", -0.1, "order"),
            ("reproduced", "s", 0.1, "order within tolerance"),
        ):
            rows = [r for r in smallest_memories(records, criterion) if r["method"] == "VQTAM"]
            xs = np.array([r["stretch"] for r in rows], dtype=float) + dx
            ys = np.array(
                [np.nan if r["smallest_memory"] is None else r["smallest_memory"] for r in rows],
                dtype=float,
            )
            none = np.isnan(ys)
            top = max(stretches) + 2.6
            ax2.plot(
                xs[~none] + rng.uniform(-0.05, 0.05, (~none).sum()),
                ys[~none] + rng.uniform(-0.1, 0.1, (~none).sum()),
                marker,
                ms=4,
                alpha=0.6,
                mfc="none" if criterion == "reproduced" else None,
                color="C0" if criterion == "in_order" else "C3",
                label=f"VQTAM, {label}",
            )
            if none.any():
                ax2.plot(xs[none], np.full(none.sum(), top), "^", color="C3", ms=5)
                ax2.annotate(
                    f"{none.sum()} case(s): no memory tried suffices",
                    (xs[none][0], top),
                    fontsize=7,
                    xytext=(-120, -12),
                    textcoords="offset points",
                )
        line = np.array([min(stretches) - 0.3, max(stretches) + 0.3])
        ax2.plot(line, line + 1, "k--", lw=1, label="prediction L + 1")
        ax2.set_xticks(stretches)
        ax2.set_yticks(range(1, max(stretches) + 3))
        ax2.set_ylim(0.5, max(stretches) + 3)
        ax2.set_xlabel("states in the repeated stretch, L")
        ax2.set_ylabel("smallest memory that reproduces")
        ax2.set_title("each geometry and seed (jittered)", fontsize=8)
        ax2.legend(fontsize=7, frameon=False, loc="upper left")
        ax2.grid(alpha=0.3)
        return fig

    return draw()


def e9_figure(records: list[dict[str, Any]], rule_max_deg: float | None = None):
    """Left: runs back on the eight (bars) and back at the state an undisturbed start would be
    at (dots), per perturbation and method. Right: the setpoints it took (median and min-max
    over the runs that came back). The judged perturbations are shaded."""
    numbers = summarize_e9(records)

    @_styled
    def draw():
        fig = _figure((7.2, 3.2))
        ax, ax2 = fig.subplots(1, 2)
        deltas = numbers["perturbations_deg"]
        pos = np.arange(len(deltas), dtype=float)
        methods = numbers["methods"]
        width = 0.8 / max(1, len(methods))
        for i, m in enumerate(methods):
            row, color = numbers[m], _E9_COLORS.get(m)
            x = pos + (i - (len(methods) - 1) / 2) * width
            ax.bar(
                x,
                100 * np.array(row["share_returned"]),
                width * 0.9,
                color=color,
                alpha=0.8,
                label=_LABELS.get(m, m),
            )
            ax.plot(x, 100 * np.array(row["share_phase_kept"]), "o", color="k", ms=3)
            steps = [
                [
                    r["steps_to_return"]
                    for r in records
                    if r["method"] == m and r["perturbation_deg"] == d and r["returned"]
                ]
                for d in deltas
            ]
            has = [bool(s_) for s_ in steps]
            med = np.array([np.median(s_) for s_ in steps if s_])
            lo = med - np.array([min(s_) for s_ in steps if s_])
            hi = np.array([max(s_) for s_ in steps if s_]) - med
            ax2.errorbar(
                x[has],
                med,
                yerr=[lo, hi],
                fmt="o",
                color=color,
                ms=4,
                capsize=3,
                label=_LABELS.get(m, m),
            )
        ax.plot([], [], "ko", ms=3, label="... at the state it should be")
        for a in (ax, ax2):
            a.set_xticks(pos, [f"{d:g}" for d in deltas])
            a.set_xlabel("start perturbation per history row (deg)")
            a.grid(alpha=0.3, axis="y")
            if rule_max_deg is not None:
                judged = [k for k, d in enumerate(deltas) if d <= rule_max_deg + 1e-12]
                if judged:
                    a.axvspan(-0.5, max(judged) + 0.5, color="0.92", zorder=0)
        ax.set_ylabel("runs back on the eight (%)")
        ax.set_ylim(0, 119)
        ax.set_yticks(range(0, 101, 20))
        title = "a whole lap in order within the run"
        if rule_max_deg is not None:
            title += f" (shaded: judged, <= {rule_max_deg:g} deg)"
        ax.set_title(title, fontsize=8)
        ax.legend(fontsize=7, frameon=False, loc="upper center", ncol=2)
        ax2.set_ylabel("setpoints before the lap starts")
        ax2.set_title("steps to return (median, min-max)", fontsize=8)
        ax2.legend(fontsize=7, frameon=False, loc="upper left")
        return fig

    return draw()
