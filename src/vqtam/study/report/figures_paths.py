"""E1's paths figure: the paper's Fig. 3 as end-effector paths, numbered without overlaps.

Re-exported by :mod:`vqtam.study.report.figures` (:func:`e1_paths`); drawn as every study figure
(:mod:`vqtam.study.report.figure_style`), its numbers placed after the layout by
:func:`_place_numbers` with :mod:`vqtam.study.report.figure_check`'s text boxes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from .figure_style import _figure, _styled

__all__ = ["e1_paths"]

_REPRODUCED = "#1f77b4"


def _eights():
    from ...robot import figure_eights

    return {e.name: e for e in figure_eights()}


@_styled
def e1_paths(result: Any):
    """Desired vs reproduced end-effector paths, one row per eight, memory 2 (left) and 1
    (right), seed 0; each panel on its own equal-scale box with tick values in metres.

    The states of the desired eight are numbered (the crossing "0,4"); a reproduced setpoint
    is numbered with its step where that number has room (:func:`_place_numbers`): the
    first visit of a place is numbered, later visits that would cover it are not.
    """
    from matplotlib.ticker import MaxNLocator

    from ...robot.figures.states import plot_path

    eights = _eights()
    names = [n for n in result.eights if n in result.traces]
    rows = max(1, len(names))
    fig = _figure((7.2, min(9.5, 2.35 * rows + 0.35)))
    labels: list[tuple[Any, list]] = []
    for row, name in enumerate(names):
        for col, memory in enumerate((2, 1)):
            tr = result.traces[name].get(memory)
            ax = fig.add_subplot(rows, 2, 2 * row + col + 1, projection="3d", proj_type="ortho")
            if tr is None:
                continue
            plot_path(eights[name], tr["ee"], None, ax=ax, number_reproduced=False)
            leg = ax.get_legend()
            if leg is not None:
                leg.remove()
            ax.set_title(f"{name}, memory {memory}", fontsize=8, pad=0)
            # the path's own box (not the robot's base): the eight fills the panel
            pts = np.vstack([eights[name].points, np.asarray(tr["ee"], dtype=float)])
            pts = pts[np.all(np.isfinite(pts), axis=1)]
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            centre, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 0.02) * 1.1
            for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
                setter(c - half, c + half)
            ax.set_box_aspect((1.0, 1.0, 1.0), zoom=0.9)
            for axis, letter in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz", strict=True):
                axis.set_major_locator(MaxNLocator(nbins=2, steps=[1, 2, 5, 10]))
                axis.set_tick_params(labelsize=6, pad=0)
                axis.set_label_text(f"{letter} (m)", fontsize=6.5)
                axis.labelpad = 2
            # the numbers are placed once the layout is known (below)
            desired = [(t.get_text(), t.get_position_3d()) for t in list(ax.texts)]
            for t in list(ax.texts):
                t.remove()
            ee = [(str(k), p) for k, p in enumerate(np.asarray(tr["ee"]), start=1)]
            labels.append((ax, desired, ee))
    handles = [
        Line2D([], [], ls="--", color="0.25", marker="o", ms=3, label="desired (state numbers)"),
        Line2D(
            [], [], color=_REPRODUCED, marker="o", mfc="none", ms=5,
            label="reproduced (step numbers where they have room)",
        ),
    ]  # fmt: skip
    fig.legend(handles=handles, loc="outside lower center", ncol=2, frameon=False)
    _place_numbers(fig, labels)
    return fig


def _place_numbers(fig, labels) -> None:
    """Number states and steps of 3-D panels in figure coordinates without covering text.

    Draws the figure once (the layout is then frozen), projects every labelled point to the
    figure and tries a few offsets around it: a desired state's number takes the free offset
    nearest above it (the least covered one if none is free), a reproduced step's number is
    left out when no offset is free.

    A number's box is measured once (one text, one layout) and moved to each offset: a text's
    window extent is its layout's box translated to its position, so the candidate boxes are
    arithmetic, and their cover of the boxes already taken is computed for all offsets at
    once (:func:`_covers`; before, one text and one Python loop over every taken box per
    offset: the lead's profile of the figure, `_place_numbers` in `cProfile`).
    """
    from mpl_toolkits.mplot3d import proj3d

    from .figure_check import drawn_texts

    taken = [box.extents for _, box in drawn_texts(fig)]
    fig.set_layout_engine("none")
    renderer = fig.canvas.get_renderer()
    w, h = fig.bbox.width, fig.bbox.height
    d = 6.0 * fig.dpi / 72.0
    desired_offsets = np.array([(0, d), (-d, d), (d, d), (-1.3 * d, 0), (1.3 * d, 0), (0, -d)])
    step_offsets = np.array([(0, -d), (d, -d), (-d, -d), (1.3 * d, 0), (-1.3 * d, 0), (0, d)])
    for ax, desired, steps in labels:
        frame = ax.bbox
        proj = ax.get_proj()
        for group, offsets, color, size, must in (
            (desired, desired_offsets, "0.15", 7.5, True),
            (steps, step_offsets, _REPRODUCED, 6.0, False),
        ):
            for text, (x, y, z) in group:
                if not text:
                    continue
                px, py, _ = proj3d.proj_transform(x, y, z, proj)
                X, Y = ax.transData.transform((px, py))
                at = np.column_stack(((X + offsets[:, 0]) / w, (Y + offsets[:, 1]) / h))
                t = fig.text(
                    *at[0], text, color=color, fontsize=size, ha="center", va="center"
                )  # fmt: skip
                first = np.asarray(t.get_window_extent(renderer).extents)
                pos = fig.transFigure.transform(at)  # where each offset puts the text, px
                boxes = first + np.tile(pos - pos[0], 2)  # (n_offsets, 4): x0, y0, x1, y1
                inside = (
                    (frame.x0 <= boxes[:, 0])
                    & (boxes[:, 2] <= frame.x1)
                    & (frame.y0 <= boxes[:, 1])
                    & (boxes[:, 3] <= frame.y1)
                )
                cover = _covers(boxes, np.asarray(taken, dtype=float).reshape(-1, 4))
                free = np.flatnonzero(inside & (cover == 0.0))
                if free.size:
                    k = int(free[0])
                elif must:
                    k = int(np.argmin(cover))  # the first of the least covered
                else:
                    t.remove()
                    continue
                t.set_position(tuple(at[k]))
                taken.append(boxes[k])


def _covers(boxes: np.ndarray, taken: np.ndarray) -> np.ndarray:
    """Area of each candidate box covered by the taken boxes, px^2.

    Parameters
    ----------
    boxes : ndarray, shape (n_boxes, 4)
        Candidates as ``(x0, y0, x1, y1)`` in display pixels.
    taken : ndarray, shape (n_taken, 4)
        Boxes already drawn, the same way.

    Returns
    -------
    ndarray, shape (n_boxes,)
        Summed intersection areas with the taken boxes that overlap a candidate by more
        than :data:`~vqtam.study.report.figure_check.TOLERANCE_PX` both ways
        (:func:`~vqtam.study.report.figure_check.boxes_overlap`); 0 when it is free.
    """
    from .figure_check import TOLERANCE_PX

    b, o = boxes[:, None, :], taken[None, :, :]
    dx = np.minimum(b[..., 2], o[..., 2]) - np.maximum(b[..., 0], o[..., 0])
    dy = np.minimum(b[..., 3], o[..., 3]) - np.maximum(b[..., 1], o[..., 1])
    hit = (dx > TOLERANCE_PX) & (dy > TOLERANCE_PX)
    return np.where(hit, dx * dy, 0.0).sum(axis=1)
