"""The study figures' common canvas and style: one look for every figure, no pyplot state.

Each figure of :mod:`vqtam.study.report.figures`, :mod:`vqtam.study.report.figures_readings` and
:mod:`vqtam.study.report.figures_beyond` is drawn on :func:`_figure`'s Agg canvas inside
:data:`STYLE` (:func:`_styled`), with the shared colours and helpers below.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["DPI", "PAGE_HEIGHT_IN", "PAGE_WIDTH_IN", "STYLE", "no_records_figure"]

_METHOD_COLORS = {"VQTAM": "#1f77b4", "LookupTable": "#d62728", "CTH": "#2ca02c"}
_NBH_COLORS = {"bubble": "#1f77b4", "gaussian": "#ff7f0e"}
_NBH_LABELS = {"bubble": "rectangular (bubble)", "gaussian": "Gaussian"}
_STILL_DEG = 1.0  # a joint whose desired angle spans less than this does not move (deg)


#: Pixels per inch of every figure, on screen and in its PNG: each figure is drawn at the size
#: it would be printed (at most :data:`PAGE_WIDTH_IN` wide), so that is >= 150 dpi in print;
#: 7.2 in at 150 dpi is 1080 px, shown 1:1 in the report's 72rem column.
DPI = 150

#: The text block of a paper page (inches): no figure is wider or taller.
PAGE_WIDTH_IN = 7.2
PAGE_HEIGHT_IN = 9.5

#: The style every figure is drawn in: matplotlib's default with the font sizes of a printed
#: figure (8 pt text, 7 pt ticks and legends). roboticstoolbox's matplotlib backend switches
#: the global style to "ggplot" with 7-point fonts when it is first imported; drawing inside
#: a fixed style keeps the figures the same whichever process imported what first.
STYLE = [
    "default",
    {
        "font.size": 8.0,
        "axes.titlesize": 8.5,
        "axes.labelsize": 8.0,
        "xtick.labelsize": 7.0,
        "ytick.labelsize": 7.0,
        "legend.fontsize": 7.0,
        "figure.titlesize": 9.0,
        "figure.dpi": DPI,
        "savefig.dpi": DPI,
    },
]


def _import_toolbox_backend() -> None:
    """Import the toolbox's matplotlib backend now, so that its style change comes first."""
    try:
        import roboticstoolbox.backends.PyPlot  # noqa: F401
    except ImportError:  # pragma: no cover - the robot extra is missing
        pass


def _styled(fn: Callable) -> Callable:
    """Draw ``fn``'s figure inside :data:`STYLE` (after the toolbox's style change)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any):
        import matplotlib.style

        _import_toolbox_backend()
        with matplotlib.style.context(STYLE):
            return fn(*args, **kwargs)

    return wrapper


def _figure(figsize):
    """A constrained-layout ``Figure`` on its own Agg canvas (never pyplot's state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if figsize[0] > PAGE_WIDTH_IN + 1e-9 or figsize[1] > PAGE_HEIGHT_IN + 1e-9:
        raise ValueError(
            f"figsize must fit a page ({PAGE_WIDTH_IN} x {PAGE_HEIGHT_IN} in), got {figsize}"
        )
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def no_records_figure(key: str):
    """A small figure that says the run has no records of ``key``."""
    fig = _figure((4.0, 1.0))
    fig.text(0.5, 0.5, f"this run has no {key} records", ha="center", va="center")
    return fig


def _pooled(rows: list[dict]) -> list[dict]:
    """The rows pooled over the eights (``eight == "all"``)."""
    return [r for r in rows if r["eight"] == "all"]


def _band(ax, x, m, h, color, label, marker="o", log_x=False):
    """A line of means ``m`` with a shaded band of half-width ``h`` at ``x``."""
    x, m, h = (np.asarray(v, dtype=float) for v in (x, m, h))
    ax.plot(x, m, marker=marker, ms=4, color=color, label=label, lw=1.5)
    ax.fill_between(x, m - h, m + h, color=color, alpha=0.2, lw=0)
    if log_x:
        ax.set_xscale("log")


def _log_ticks(ax, values=None, axis: str = "x") -> None:
    """Ticks a reader can read on a log axis: at the data's values (when given, up to 8) or
    at 1, 2, 5 x 10^k, labelled as plain numbers (thousands as "2.5k")."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, NullFormatter

    target = ax.xaxis if axis == "x" else ax.yaxis
    vals = sorted({float(v) for v in values if v > 0}) if values is not None else []
    gap = 0.08  # decades: values closer than this would print on top of each other
    if axis == "x" and len(vals) >= 2:  # and labels wider than their spacing run together
        axis_in = ax.get_position().width * ax.figure.get_figwidth() * 0.8
        decades = np.log10(vals[-1]) - np.log10(vals[0])
        widest = max(len(f"{v:g}") for v in vals)
        label_in = 0.6 * widest * 7.0 / 72.0 + 0.08
        gap = max(gap, label_in / axis_in * decades * 1.1)
    kept: list[float] = []
    for v in vals:
        if not kept or np.log10(v) - np.log10(kept[-1]) >= gap:
            kept.append(v)
    if 2 <= len(kept) <= 8:
        target.set_major_locator(FixedLocator(kept))
    else:
        target.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    target.set_major_formatter(
        FuncFormatter(lambda v, _pos: f"{v / 1000:g}k" if v >= 1000 else f"{v:g}")
    )
    target.set_minor_formatter(NullFormatter())


def _sqrt_axis(ax, levels, second=None, fontsize: float = 7.0) -> None:
    """A square-root variance axis with a tick at every level, labelled where it has room.

    Parameters
    ----------
    ax : matplotlib Axes
    levels : sequence of float
        The variances (deg^2, >= 0) on the grid: each gets a tick.
    second : callable, optional
        ``second(level) -> str``: a second line under each labelled tick (e.g. the noise as a
        fraction of the state spacing).
    fontsize : float
        Of the tick labels (points).

    Notes
    -----
    A level is labelled when its label and its labelled neighbours' fit side by side on the
    axis (width estimated from the axes' width and 0.6 em per character, with a margin);
    the two ends are placed first, then the largest levels; the others stay unlabelled minor
    ticks, so that
    labels never run together ("0.000.040.09").
    """
    levels = sorted({float(v) for v in levels})
    ax.set_xscale("function", functions=(lambda v: np.sqrt(np.maximum(v, 0.0)), np.square))
    top = max(levels) if levels else 1.0
    ax.set_xlim(0.0, top * 1.04)
    span = np.sqrt(top * 1.04)
    # the axes' width once the layout has made room for labels: about 80 % of its slot
    axis_in = ax.get_position().width * ax.figure.get_figwidth() * 0.8
    text = {v: f"{v:g}" + ("" if second is None else f"\n{second(v)}") for v in levels}

    def half(v):  # half a label's width, as a fraction of the axis
        chars = max(len(line) for line in text[v].splitlines())
        return (0.6 * chars * fontsize / 72.0 + 0.06) / 2.0 / axis_in

    labelled: list[float] = []
    # the ends first (noise-free and the largest), then from the largest down: sparse there
    for v in [*levels[-1:], *levels[:1], *reversed(levels[1:-1])]:
        if all(abs(np.sqrt(v) - np.sqrt(w)) / span >= half(v) + half(w) for w in labelled):
            labelled.append(v)
    labelled.sort()
    ax.set_xticks(labelled, [text[v] for v in labelled], fontsize=fontsize)
    ax.set_xticks([v for v in levels if v not in labelled], minor=True)
