"""Figures of the study's extra readings: E1r's noise ratio, E3's three readings, E4's widths.

Kept apart from :mod:`vqtam.study.report.figures` (the paper's figures); same style and helpers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..stats import mean_ci, noise_ratio_cells
from . import summary
from .figure_style import (
    _METHOD_COLORS,
    _band,
    _figure,
    _log_ticks,
    _pooled,
    _sqrt_axis,
    _styled,
    no_records_figure,
)

__all__ = ["e1_noise_ratio", "e3_readings", "e4_sigma0"]

_READING_TITLES = {
    "E3": "closed loop, fresh noise\neach step (headline)",
    "E3_one_step": "open-loop one-step\n(recorded windows)",
    "E3_delay_line": "closed loop, sensor noise\nkept in the delay line",
}


@_styled
def e3_readings(result: Any):
    """E3: NRMSE against the variance for each reading, three methods, same draws."""
    from ..claims.common import smallest_spacing_deg
    from ..claims.noise import judged_max_variance, noise_norm_deg

    tables = [k for k in _READING_TITLES if result.tables.get(k)]
    spacing = smallest_spacing_deg()
    judged = judged_max_variance(spacing)
    fig = _figure((min(7.2, 2.4 * len(tables) + 0.3), 3.0))
    axes = np.atleast_1d(fig.subplots(1, len(tables), sharey=True))
    for ax, table in zip(axes, tables, strict=True):
        rows = _pooled(summary.e3_rows(result.tables, table))
        levels = sorted({r["variance_deg2"] for r in rows})
        for method, color in _METHOD_COLORS.items():
            rs = [r for r in rows if r["method"] == method]
            if rs:
                _band(
                    ax,
                    [r["variance_deg2"] for r in rs],
                    [r["nrmse_setpoints_deg"] for r in rs],
                    [r["nrmse_setpoints_ci95_deg"] for r in rs],
                    color,
                    method,
                )
        _sqrt_axis(ax, levels, lambda v: f"{noise_norm_deg(v) / spacing:.2f}")
        ax.axvline(judged, color="0.4", ls="--", lw=0.8)
        ax.set_title(_READING_TITLES[table], fontsize=7.5)
        ax.set_xlabel("variance sigma^2 (deg^2, sqrt axis)\n2nd line: noise norm / state spacing")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("NRMSE of the setpoints (deg)")
    axes[0].legend(frameon=False, loc="upper left")
    return fig


@_styled
def e4_sigma0(result: Any):
    """E4: bubble (radius 25) against the Gaussian at each sigma0, closed loop and one-step."""
    e4 = result.tables["E4"]
    other = result.tables.get("E4_sigma0") or []
    fig = _figure((7.2, 3.0))
    axes = fig.subplots(1, 2, sharey=True)
    series = [("bubble, radius 25", [r for r in e4 if r["neighborhood"] == "bubble"], "#1f77b4")]
    series.append(
        ("Gaussian, sigma0 25", [r for r in e4 if r["neighborhood"] == "gaussian"], "#ff7f0e")
    )
    colors = ("#9467bd", "#8c564b", "#e377c2")
    for s0, c in zip(sorted({r["sigma0"] for r in other}, reverse=True), colors, strict=False):
        series.append((f"Gaussian, sigma0 {s0:g}", [r for r in other if r["sigma0"] == s0], c))
    for ax, (value, title) in zip(
        axes,
        (("nrmse_setpoints", "closed loop"), ("nrmse_one_step", "open-loop one-step")),
        strict=True,
    ):
        for label, recs, color in series:
            if not recs or value not in recs[0]:
                continue
            epochs = sorted({r["epochs"] for r in recs})
            stats = [mean_ci([r[value] for r in recs if r["epochs"] == ep]) for ep in epochs]
            _band(
                ax,
                epochs,
                [np.rad2deg(m) for m, _, _ in stats],
                [np.rad2deg(h) for _, h, _ in stats],
                color,
                label,
                log_x=True,
            )
        ax.set_title(title)
        ax.set_xlabel("training epochs")
        _log_ticks(ax, [r["epochs"] for r in e4])
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("NRMSE (deg)")
    axes[1].legend(frameon=False)
    return fig


def e1_noise_ratio(result: Any):
    """E1r's grid as a heat map: share of memory-1 runs in sequence, counts written in."""
    recs = result.tables.get("E1_ratio") or []
    if not recs:
        return no_records_figure("E1_ratio")
    cs = noise_ratio_cells(recs)
    teach = sorted({c["teaching_std_deg"] for c in cs})
    track = sorted({c["tracking_std_deg"] for c in cs})
    grid = np.array(
        [
            [
                next(c for c in cs if c["teaching_std_deg"] == a and c["tracking_std_deg"] == b)
                for b in track
            ]
            for a in teach
        ]
    )
    share = np.array([[c["share"] for c in row] for row in grid])
    fig = _figure((4.6, 3.6))
    ax = fig.subplots()
    im = ax.imshow(share, vmin=0, vmax=1, cmap="viridis", origin="lower")
    for i in range(len(teach)):
        for j in range(len(track)):
            c = grid[i, j]
            ax.text(
                j,
                i,
                f"{c['in_sequence']}/{c['runs']}\nratio {c['ratio']:g}",
                ha="center",
                va="center",
                fontsize=8,
                color="white" if c["share"] < 0.6 else "black",
            )
    ax.set_xticks(range(len(track)), [f"{b:g}" for b in track])
    ax.set_yticks(range(len(teach)), [f"{a:g}" for a in teach])
    ax.set_xlabel("tracking noise of the loop (deg per joint)")
    ax.set_ylabel("teaching noise of the recording (deg)")
    ax.set_title(
        "memory 1, crossing recorded at each pass:\nruns in the eight's sequence", fontsize=9
    )
    fig.colorbar(im, ax=ax, label="share of runs")
    return fig
