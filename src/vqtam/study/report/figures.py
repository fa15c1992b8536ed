"""Figures of the paper study (matplotlib, Agg canvas, never pyplot's global state).

Each function takes a :class:`~vqtam.study.runner.run.StudyResult` and returns a
``matplotlib.figure.Figure``; angles are shown in degrees. The canvas, style and shared
helpers are :mod:`vqtam.study.report.figure_style`'s. The 3-D figures of E1 reuse
:mod:`vqtam.robot.figures.states` (the arm drawn by roboticstoolbox's matplotlib backend).

=====================  =====================================================================
:func:`e1_paths`       the paper's Fig. 3 as paths: desired vs reproduced end-effector paths,
                       numbered, memory 2 and memory 1, every eight (seed 0)
:func:`e1_states`      the paper's Fig. 3: the arm in each state of one lap, one eight
:func:`e2_memory`      Fig. 4a: NRMSE against the memory order
:func:`e3_noise`       Fig. 4b: NRMSE against the input-noise variance, three methods
:func:`e4_epochs`      Fig. 5a: NRMSE against training epochs, both neighbourhoods
:func:`e5_base_joint`  Fig. 5b: retrieved vs desired base-joint angle
:func:`e6_robot`       E6: robot conditions and tracking noise
:func:`e6_training`    E6: training parameters one at a time
=====================  =====================================================================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...report.content import counted
from . import summary
from .figure_style import (
    _METHOD_COLORS,
    _NBH_COLORS,
    _NBH_LABELS,
    _STILL_DEG,
    _band,
    _figure,
    _log_ticks,
    _pooled,
    _sqrt_axis,
    _styled,
)
from .figures_paths import e1_paths

__all__ = [
    "e1_paths",
    "e1_states",
    "e2_memory",
    "e3_noise",
    "e4_epochs",
    "e5_base_joint",
    "e6_robot",
    "e6_training",
]


def _eights():
    from ...robot import figure_eights

    return {e.name: e for e in figure_eights()}


# ------------------------------------------------------------------------------ E1
@_styled
def e1_states(result: Any, memory: int, eight: str | None = None, n_states: int = 9):
    """The arm in each of the first ``n_states`` states (start first), one eight, seed 0."""
    from ...robot.figures.states import plot_states

    eights = _eights()
    name = eight or result.eights[result.settings.figure_eight]
    tr = result.traces[name][memory]
    joints = tr["joints"][:n_states]
    return plot_states(
        joints,
        desired=eights[name],
        ncols=3,
        panel_size=2.4,
        title=f"{name}, memory {memory}: states 0-{len(joints) - 1} of the closed-loop "
        "reproduction\n(measured joints; open circle: end-effector; dashed: the desired eight)",
    )


# ------------------------------------------------------------------------------ E2
@_styled
def e2_memory(result: Any):
    """Fig. 4a: NRMSE of the setpoints against the memory order (mean ± 95 % CI)."""
    rows = summary.e2_rows(result.tables)
    fig = _figure((7.2, 2.9))
    ax, ax2 = fig.subplots(1, 2)
    for name in result.eights:
        rs = [r for r in rows if r["eight"] == name]
        ax.plot(
            [r["memory"] for r in rs],
            [r["nrmse_setpoints_deg"] for r in rs],
            "-",
            lw=0.8,
            alpha=0.6,
            label=name,
        )
    pooled = _pooled(rows)
    ax.errorbar(
        [r["memory"] for r in pooled],
        [r["nrmse_setpoints_deg"] for r in pooled],
        yerr=[r["nrmse_setpoints_ci95_deg"] for r in pooled],
        fmt="ko-",
        ms=4,
        capsize=3,
        label="all eights (mean ± 95 % CI)",
    )
    ax.set_xlabel("memory order n_theta")
    ax.set_ylabel("NRMSE of the setpoints (deg)")
    ax.set_title("NRMSE vs memory order")
    ax.legend(frameon=False)
    ax.grid(alpha=0.3)
    ax2.bar([r["memory"] for r in pooled], [r["whole_eight_pct"] for r in pooled], color="0.5")
    ax2.set_xlabel("memory order n_theta")
    ax2.set_ylabel("runs reproducing the whole eight (%)")
    ax2.set_ylim(0, 105)
    ax2.set_title("all 7 states in the eight's order")
    ax2.grid(alpha=0.3, axis="y")
    return fig


# ------------------------------------------------------------------------------ E3
@_styled
def e3_noise(result: Any):
    """Fig. 4b: NRMSE against the variance of the input noise (deg^2), three methods."""
    rows = _pooled(summary.e3_rows(result.tables))
    fig = _figure((7.2, 2.9))
    ax, ax2 = fig.subplots(1, 2)
    levels = sorted({r["variance_deg2"] for r in rows})
    for method, color in _METHOD_COLORS.items():
        rs = [r for r in rows if r["method"] == method]
        if not rs:
            continue
        x = [r["variance_deg2"] for r in rs]
        _band(
            ax,
            x,
            [r["nrmse_setpoints_deg"] for r in rs],
            [r["nrmse_setpoints_ci95_deg"] for r in rs],
            color,
            method,
        )
        ax2.plot(x, [r["whole_eight_pct"] for r in rs], "o-", ms=4, color=color, label=method)
    for a in (ax, ax2):
        _sqrt_axis(a, levels)
        a.set_xlabel("variance sigma^2 of the input noise (deg^2, sqrt scale)")
        a.grid(alpha=0.3)
    ax.set_ylabel("NRMSE of the setpoints (deg)")
    ax.set_title("NRMSE vs noise variance (mean ± 95 % CI)")
    ax.legend(frameon=False)
    ax2.set_ylabel("runs reproducing the whole eight (%)")
    ax2.set_ylim(-3, 103)
    ax2.set_title("reproduction kept")
    return fig


# ------------------------------------------------------------------------------ E4, E5
@_styled
def e4_epochs(result: Any):
    """Fig. 5a: NRMSE against training epochs, Gaussian vs rectangular neighbourhood."""
    rows = _pooled(summary.e4_rows(result.tables))
    fig = _figure((7.2, 2.9))
    ax, ax2 = fig.subplots(1, 2)
    for nbh, color in _NBH_COLORS.items():
        rs = [r for r in rows if r["neighborhood"] == nbh]
        x = [r["epochs"] for r in rs]
        _band(
            ax,
            x,
            [r["nrmse_setpoints_deg"] for r in rs],
            [r["nrmse_setpoints_ci95_deg"] for r in rs],
            color,
            _NBH_LABELS[nbh],
            log_x=True,
        )
        ax2.plot(
            x, [r["whole_eight_pct"] for r in rs], "o-", ms=4, color=color, label=_NBH_LABELS[nbh]
        )
    ax2.set_xscale("log")
    epochs = [r["epochs"] for r in rows]
    for a in (ax, ax2):
        a.set_xlabel("training epochs (T = epochs x 8 pairs)")
        a.grid(alpha=0.3, which="both")
        _log_ticks(a, epochs)
    ax.set_ylabel("NRMSE of the setpoints (deg)")
    ax.set_title("NRMSE vs training epochs (mean ± 95 % CI)")
    ax.legend(frameon=False)
    ax2.set_ylabel("runs reproducing the whole eight (%)")
    ax2.set_ylim(-3, 103)
    ax2.set_title("reproduction reached")
    return fig


@_styled
def e5_base_joint(result: Any):
    """Fig. 5b: retrieved (mean ± CI over seeds) and desired base-joint angle per step."""
    rows = summary.e5_rows(result.tables)
    epochs = list(result.settings.e5_epochs)
    names = result.eights
    fig = _figure((7.2, 2.1 * len(epochs) + 0.4))
    axes = np.atleast_2d(fig.subplots(len(epochs), len(names), squeeze=False))
    for i, ep in enumerate(epochs):
        for j, name in enumerate(names):
            ax = axes[i, j]
            for nbh, color in _NBH_COLORS.items():
                rs = sorted(
                    (
                        r
                        for r in rows
                        if r["epochs"] == ep and r["eight"] == name and r["neighborhood"] == nbh
                    ),
                    key=lambda r: r["step"],
                )
                if not rs:
                    continue
                x = [r["step"] for r in rs]
                _band(
                    ax,
                    x,
                    [r["retrieved_deg"] for r in rs],
                    [r["retrieved_ci95_deg"] for r in rs],
                    color,
                    _NBH_LABELS[nbh],
                    marker=".",
                )
            rs = sorted(
                (
                    r
                    for r in rows
                    if r["epochs"] == ep and r["eight"] == name and r["neighborhood"] == "bubble"
                ),
                key=lambda r: r["step"],
            )
            ax.plot(
                [r["step"] for r in rs],
                [r["desired_deg"] for r in rs],
                "ks",
                mfc="none",
                ms=5,
                label="desired",
            )
            ax.set_title(f"{name}, {ep} epochs", fontsize=7.5)
            ax.tick_params(labelsize=6.5)
            ax.grid(alpha=0.3)
            desired = [r["desired_deg"] for r in rs]
            if desired and np.ptp(desired) < _STILL_DEG:
                # the base joint does not move on this eight: say so instead of plotting noise
                ax.set_facecolor("0.96")
                ax.set_ylim(-5, 5)
                ax.text(
                    0.5,
                    0.82,
                    "the base joint\ndoes not move on\nthis eight (desired 0 deg)",
                    transform=ax.transAxes,
                    ha="center",
                    va="top",
                    fontsize=6.5,
                    color="0.3",
                )
            if j == 0:
                ax.set_ylabel("base joint (deg)", fontsize=8)
            if i == len(epochs) - 1:
                ax.set_xlabel("step", fontsize=8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, frameon=False)
    return fig


# ------------------------------------------------------------------------------ E6
@_styled
def e6_robot(result: Any):
    """E6: NRMSE under each dynamic-PUMA condition, and against the tracking noise."""
    fig = _figure((7.2, 3.6))
    ax, ax2 = fig.subplots(1, 2, width_ratios=(1.5, 1))
    rows = summary.e6_robot_rows(result.tables)
    if rows:
        y = np.arange(len(rows))
        for k, (f, label, color) in enumerate(
            (
                ("nrmse_measured", "measured joints vs desired", "#9467bd"),
                ("nrmse_setpoints", "setpoints vs desired", "#1f77b4"),
                ("nrmse_retrieval", "setpoints vs recorded (retrieval)", "#2ca02c"),
            )
        ):
            ax.barh(
                y + (k - 1) * 0.27,
                [r[f + "_deg"] for r in rows],
                height=0.27,
                xerr=[r[f + "_ci95_deg"] for r in rows],
                color=color,
                label=label,
                error_kw={"lw": 0.8},
            )
        ax.set_yticks(
            y, [r["condition"] + ("" if r["in_rule"] else " (stress)") for r in rows], fontsize=7
        )
        ax.invert_yaxis()
        ax.set_xlabel("NRMSE (deg)")
        ax.set_title(
            f"{getattr(result.settings, 'plant', 'dynamic')} PUMA, computed torque with the "
            "nominal model\n"
            f"({counted(result.settings.n_dynamic_seeds, 'seed')} x 4 eights)",
            fontsize=7.5,
        )
        fig.legend(
            *ax.get_legend_handles_labels(), frameon=False, loc="outside lower center", ncol=3
        )
        ax.grid(alpha=0.3, axis="x")
    rows = summary.e6_tracking_rows(result.tables)
    x = [r["tracking_std_deg"] for r in rows]
    for f, label, color in (
        ("nrmse_measured", "measured vs desired", "#9467bd"),
        ("nrmse_setpoints", "setpoints vs desired", "#1f77b4"),
        ("nrmse_retrieval", "setpoints vs recorded", "#2ca02c"),
    ):
        _band(
            ax2, x, [r[f + "_deg"] for r in rows], [r[f + "_ci95_deg"] for r in rows], color, label
        )
    ax2.set_xlabel("tracking noise (deg per joint)")
    ax2.set_ylabel("NRMSE (deg)")
    ax2.set_title("teaching and reproduction\nwith tracking noise", fontsize=7.5)
    ax2.grid(alpha=0.3)
    return fig


@_styled
def e6_training(result: Any):
    """E6: NRMSE and share of reproduced eights against each training parameter."""
    rows = summary.e6_training_rows(result.tables)
    params = list(dict.fromkeys(r["parameter"] for r in rows))
    fig = _figure((min(7.2, 1.8 * max(1, len(params))), 2.7))
    axes = np.atleast_1d(fig.subplots(1, len(params), squeeze=False)[0])
    for ax, name in zip(axes, params, strict=True):
        rs = [r for r in rows if r["parameter"] == name]
        x = [r["value"] for r in rs]
        _band(
            ax,
            x,
            [r["nrmse_setpoints_deg"] for r in rs],
            [r["nrmse_setpoints_ci95_deg"] for r in rs],
            "#1f77b4",
            "NRMSE",
            log_x=True,
        )
        ax.axvline(rs[0]["paper_value"], color="0.4", ls="--", lw=0.8)
        ax.set_yscale("log")
        _log_ticks(ax, x, "x")
        _log_ticks(ax, None, "y")
        ax.set_xlabel(name + " (dashed: paper)", fontsize=7)
        ax.tick_params(labelsize=6.5)
        ax.grid(alpha=0.3, which="both")
        tw = ax.twinx()
        tw.plot(x, [r["whole_eight_pct"] for r in rs], "s:", color="0.3", ms=3)
        tw.set_ylim(-3, 103)
        tw.tick_params(labelsize=6.5)
        if name == params[-1]:
            tw.set_ylabel("whole eight (%), squares", fontsize=7)
    axes[0].set_ylabel("NRMSE of the setpoints (deg)", fontsize=7)
    return fig
