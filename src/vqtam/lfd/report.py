"""The LASA report: the table, the verdicts in words, and the figures.

:func:`build_sections` turns an :class:`vqtam.lfd.bench.LfdResult` into sections of the generic
writer :func:`vqtam.report.write_report`; :func:`write_lfd_report` writes them. The text about
where VQTAM wins and loses is computed from the numbers of the run, never written in advance.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..report import Figure, Section, Table, write_report
from .bench import REACHED_MM, LfdResult
from .methods import METHODS
from .metrics import METRICS

__all__ = ["build_sections", "headline", "write_lfd_report"]

_COLOURS = {
    "vqtam": "tab:red",
    "vqtam-llm": "tab:orange",
    "vqtam-ksom": "tab:brown",
    "lookup-table": "tab:pink",
    "dmp": "tab:blue",
    "promp": "tab:green",
    "gmr": "tab:purple",
    "gmr-ds": "tab:cyan",
}


def _colour(method: str, k: int) -> str:
    return _COLOURS.get(method, f"C{k % 10}")


def _label(method: str) -> str:
    return METHODS[method]().label


def _fmt(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.2f}"


def headline(result: LfdResult) -> list[dict[str, Any]]:
    """The headline rows: per method, mean ± std (median) of each measure over shapes."""
    rows = []
    for r in result.summary():
        row = {"method": _label(r["method"]), "family": r["family"]}
        for metric in METRICS:
            row[f"{metric} (mm)"] = (
                f"{_fmt(r[f'{metric}_mean'])} ± {_fmt(r[f'{metric}_std'])} "
                f"({_fmt(r[f'{metric}_median'])})"
            )
        row["reached target"] = r["reached"]
        row["within 1 mm"] = r["arrived"]
        row["best NRMSE on"] = r["best_nrmse"]
        row["ms per shape"] = f"{r['time_ms']:.0f}"
        rows.append(row)
    return rows


def _verdict(result: LfdResult) -> str:
    """Where VQTAM wins and loses, in words, from the numbers."""
    summary = {r["method"]: r for r in result.summary()}
    order = sorted(summary, key=lambda m: summary[m]["nrmse_mean"])
    lines = [
        "Ranking by mean NRMSE over the shapes (lower is better): "
        + ", ".join(f"{_label(m)} {summary[m]['nrmse_mean']:.2f} mm" for m in order)
        + "."
    ]
    if "vqtam" not in summary:
        return "\n".join(lines)
    v = summary["vqtam"]
    peers = [m for m in result.methods if m != "vqtam"]
    nv = result.values("vqtam", "nrmse")
    final = result.values("vqtam", "final")
    missed = [s for s, f in zip(result.shapes, final, strict=True) if not f <= REACHED_MM]
    items = []
    for m in peers:
        np_ = result.values(m, "nrmse")
        wins = int(np.sum(nv < np_))
        s = summary[m]
        items.append(
            f"- against **{_label(m)}**: VQTAM has the lower NRMSE on {wins} of "
            f"{len(nv)} shapes; mean NRMSE {v['nrmse_mean']:.2f} vs {s['nrmse_mean']:.2f} mm, "
            f"median {v['nrmse_median']:.2f} vs {s['nrmse_median']:.2f} mm, mean final-point "
            f"error {v['final_mean']:.2f} vs {s['final_mean']:.2f} mm"
        )
    lines.append("")
    lines.append("Plain VQTAM, shape by shape:")
    lines.extend(items)
    lines.append("")
    if missed:
        lines.append(
            f"**Where VQTAM loses.** On {len(missed)} of {len(nv)} shapes its reproduction "
            f"ends more than {REACHED_MM:g} mm from the target ({', '.join(missed)}): the "
            "free-running map either stalls at a prototype whose successor maps back to "
            "itself, or is carried onto a neighbouring demonstration's branch and follows it. "
            "The time-indexed primitives (DMP, ProMP, GMR) cannot stall: a phase variable "
            "drives them to the end, where DMP has the training demonstrations' mean end point "
            "as its goal and ProMP and GMR learned the end point at phase 1. "
            "VQTAM's answer is also a staircase of prototypes (eq. 10), so its accuracy is "
            "bounded by the number of neurons; the local-linear outputs are meant to lift that "
            "bound."
        )
    else:
        lines.append(f"VQTAM reached the target (within {REACHED_MM:g} mm) on every shape.")
    return "\n".join(lines)


#: Length of the scale bar drawn in every cell of a reproduction grid, mm.
_SCALE_MM = 10.0


def _grid_figure(result: LfdResult, method: str, k: int):
    """Every shape in its own cell of one Axes (one Axes, not 30: the grid renders in a
    fraction of a second; each cell is scaled to fit and carries a 10 mm scale bar)."""
    from matplotlib.figure import Figure as MplFigure

    n = len(result.per_shape)
    cols = min(6, max(n, 3))
    rows = math.ceil(n / cols)
    fig = MplFigure(figsize=(2.6 * cols, 2.5 * rows + 1.0))
    top = 1.0 - 1.0 / fig.get_figheight()  # room for the title, one inch
    ax = fig.add_axes((0.01, 0.01, 0.98, top - 0.01))
    ax.set_xlim(0.0, cols)
    ax.set_ylim(-rows, 0.0)
    ax.set_aspect("equal")
    ax.axis("off")
    gap = np.full((1, 2), np.nan)  # one line per kind of curve, the pieces split by NaN
    train, test, reps, starts, bars = [], [], [], [], []
    for c, s in enumerate(result.per_shape):
        col, row = c % cols, c // cols
        pts = np.vstack([*s.train, s.test])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        scale = 0.72 / max(float(np.max(hi - lo)), 1e-9)  # cell units per mm
        mid = 0.5 * (lo + hi)
        centre = np.array([col + 0.5, -row - 0.55])

        def place(y, mid=mid, scale=scale, centre=centre):
            return (np.asarray(y) - mid) * scale + centre

        train += [piece for y in s.train for piece in (place(y), gap)]
        test += [place(s.test), gap]
        rep = s.reproductions.get(method)
        if rep is not None:
            # kept in the cell's box, so a diverged reproduction stays in its cell
            box = np.array([[-0.49, -0.44], [0.49, 0.33]]) + centre
            shown = np.clip(place(rep), box[0], box[1])
            reps += [shown, gap]
            starts.append(shown[0])
            title = f"{s.name}\nNRMSE {s.metrics[method]['nrmse']:.1f} mm"
        else:
            title = f"{s.name}\n(failed)"
        ax.text(col + 0.5, -row - 0.02, title, ha="center", va="top", fontsize=8)
        x0, y0 = col + 0.06, -row - 0.95
        bars += [np.array([[x0, y0], [x0 + _SCALE_MM * scale, y0]]), gap]
        ax.text(x0, y0 + 0.02, f"{_SCALE_MM:g} mm", fontsize=6, color="0.3", va="bottom")
    ax.plot(*np.vstack(train).T, color="0.82", lw=0.8)
    ax.plot(*np.vstack(test).T, "k--", lw=1.0)
    if reps:
        ax.plot(*np.vstack(reps).T, color=_colour(method, k), lw=1.4)
        ax.plot(*np.array(starts).T, "o", color="k", ms=3)
    ax.plot(*np.vstack(bars).T, color="0.3", lw=1.5)
    fig.suptitle(
        f"{_label(method)}: held-out demonstration (black dashed) and its reproduction "
        f"(colour) from its start (dot)\ngrey: the training demonstrations; each cell scaled "
        "to its shape (bar: 10 mm)",
        fontsize=10,
    )
    return fig


def _box_figure(result: LfdResult):
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(4.2 * len(METRICS), 3.8), layout="constrained")
    axes = fig.subplots(1, len(METRICS))
    labels = [_label(m) for m in result.methods]
    for ax, (metric, text) in zip(axes, METRICS.items(), strict=True):
        data = [result.values(m, metric) for m in result.methods]
        data = [d[np.isfinite(d)] for d in data]
        floor = 1e-3
        bp = ax.boxplot([np.maximum(d, floor) for d in data], showmeans=True)
        for k, (m, box) in enumerate(zip(result.methods, bp["boxes"], strict=True)):
            box.set_color(_colour(m, k))
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=30, ha="right", fontsize=8)
        ax.set_yscale("log")
        ax.set_title(text, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Spread over the shapes (box: quartiles, triangle: mean; log scale)")
    return fig


def build_sections(result: LfdResult, command: str | None = None) -> list[Section]:
    """The report's sections for a run (see :func:`write_lfd_report`)."""
    p = result.protocol
    sections = []
    summary_rows = result.summary()
    head = Table(
        "headline",
        headline(result),
        caption=f"{len(result.shapes)} LASA shapes: mean ± standard deviation (median)",
    )
    sections.append(
        Section(
            "Result",
            _verdict(result),
            [
                head,
                Figure("spread", _box_figure(result), "Each measure over the shapes, per method."),
            ],
        )
    )
    skipped = ""
    if result.skipped:
        skipped = "\n\n**Not run** (registered, not available in this build):\n" + "\n".join(
            f"- `{m}`: {why}" for m, why in result.skipped.items()
        )
    settings_rows = []
    for m in result.methods:
        method = METHODS[m]()
        settings_rows.append(
            {
                "method": m,
                "label": method.label,
                "family": method.family,
                "settings": ", ".join(f"{k}={v}" for k, v in method.settings().items()),
            }
        )
    sections.append(
        Section(
            "Protocol",
            f"""For every shape, the 7 demonstrations (1000 samples each, uniform in time,
millimetres) are resampled to {p.n_points} states uniformly in time, which keeps the recorded
speed profile. Each method learns from demonstrations 1-{p.n_train} and reproduces
demonstration {p.test_demo + 1} from its start: the autoregressive methods are given its first
states (2 for a memory-2 delay line) and run free, each prediction fed back; the time-indexed
ones are given its first state and run over the phase 0..1. The reproduction and the
demonstration are resampled to {p.metric_points} states and compared:

- **NRMSE**: the paper's eq. 14, RMS of the time-aligned difference over both coordinates, mm;
- **DTW**: dynamic-time-warping distance (Euclidean local cost) divided by {p.metric_points},
  mm per state: the shape of the path whatever the timing;
- **final**: distance between the last states, mm ("reached target": at most {REACHED_MM:g} mm).

The settings are the same for every shape; shape k uses random_state {p.seed} + k. VQTAM (and
every autoregressive model of the registry) sees the state [position, 10 x velocity per
sample]: on positions alone it stops where the pen moves slowly (the demonstrations start and
end at rest). The settings were chosen on a validation split (train on demonstrations 1-5,
test on 6), never on demonstration 7; see docs/lfd.md.{skipped}""",
            [Table("settings", settings_rows, caption="Methods and their settings")],
        )
    )
    wide = []
    for s in result.per_shape:
        row: dict[str, Any] = {"shape": s.name}
        for m in result.methods:
            row[_label(m)] = s.metrics[m]["nrmse"]
        wide.append(row)
    sections.append(
        Section(
            "Shape by shape",
            "NRMSE (mm) of each method on each shape; every measure of every pair is in "
            "`tables/per_shape.csv`.",
            [
                Table(
                    "nrmse_by_shape", wide, caption="NRMSE per shape, mm", float_format="{:.2f}"
                ),
                Table(
                    "per_shape",
                    result.per_shape_rows(),
                    caption="Every measure, every shape and method",
                    float_format="{:.3g}",
                ),
            ],
        )
    )
    figs = [
        Figure(f"grid_{m}", _grid_figure(result, m, k), f"{_label(m)} on every shape.", dpi=80)
        for k, m in enumerate(result.methods)
    ]
    sections.append(
        Section("Reproductions", "Demonstration vs reproduction, one grid per method.", figs)
    )
    run = (
        f"{len(result.shapes)} shapes x {len(result.methods)} methods in "
        f"{result.wall_s:.1f} s wall time with {result.n_jobs} worker process(es)."
    )
    if command:
        run += f"\n\nReproduce with:\n\n```\n{command}\n```"
    sections.append(Section("Run", run))
    sections[0].items.append(
        Table("summary", summary_rows, caption="Summary, full precision", float_format="{:.3g}")
    )
    return sections


def _render(figure: Figure) -> None:
    """Render ``figure`` to PNG bytes in place, without the tight bounding box (every figure
    here lays itself out: one more draw per figure would double the writing time)."""
    import io

    buf = io.BytesIO()
    figure.figure.savefig(buf, format="png", dpi=figure.dpi)
    figure.figure = buf.getvalue()


def write_lfd_report(
    out_dir, result: LfdResult, command: str | None = None, *, progress: bool = False
) -> Path:
    """Write the LASA report folder (HTML, Markdown, PNG, CSV, JSON) atomically.

    Parameters
    ----------
    out_dir : path-like
    result : LfdResult
    command : str, optional
        The command line that reproduces the run, printed in the report.
    progress : bool, default=False
        Show a progress bar (tqdm, standard error) over the figures as they are drawn.

    Returns
    -------
    pathlib.Path
    """
    sections = build_sections(result, command)
    figures = [item for sec in sections for item in sec.items if isinstance(item, Figure)]
    from tqdm.auto import tqdm

    for fig in tqdm(figures, desc="LASA report", unit="figure", disable=not progress):
        _render(fig)
    numbers = {
        "protocol": vars(result.protocol),
        "shapes": result.shapes,
        "methods": result.methods,
        "skipped": result.skipped,
        "wall_s": result.wall_s,
        "n_jobs": result.n_jobs,
        "command": command,
    }
    return write_report(
        out_dir,
        "VQTAM against DMP, ProMP and GMR on the LASA handwriting data set",
        sections,
        numbers=numbers,
    )
