"""Checks that a study figure is fit to print: its text does not overlap, its resolution.

:func:`drawn_texts` draws a figure once and records every piece of text that the renderer
actually drew (titles, axis labels, tick labels of 2-D and 3-D axes, legends, annotations),
with its bounding box in display pixels; :func:`text_overlaps` lists the pairs whose boxes
intersect. The tests run them on every figure of the report (:data:`vqtam.study.report.write.
FIGURES`), and :func:`vqtam.study.report.figures.e1_paths` uses :func:`boxes_overlap` to place its
step numbers where they do not cover other text.
"""

from __future__ import annotations

import contextlib
from typing import Any

__all__ = ["boxes_overlap", "drawn_texts", "printed_dpi", "text_overlaps"]

#: Two boxes overlapping by no more than this (pixels, in both directions) do not count:
#: antialiased glyph boxes of neighbouring tick labels touch without covering each other.
TOLERANCE_PX = 0.5


def boxes_overlap(a: Any, b: Any, tol: float = TOLERANCE_PX) -> bool:
    """True if the ``Bbox``-es ``a`` and ``b`` overlap by more than ``tol`` pixels both ways."""
    dx = min(a.x1, b.x1) - max(a.x0, b.x0)
    dy = min(a.y1, b.y1) - max(a.y0, b.y0)
    return dx > tol and dy > tol


@contextlib.contextmanager
def _recording(out: list):
    """Record ``(text, bbox)`` for every ``Text`` drawn while inside (matplotlib's draw)."""
    from matplotlib.text import Text

    draw = Text.draw

    def recorded(self, renderer):
        draw(self, renderer)
        if self.get_visible() and self.get_text().strip():
            out.append((self, self.get_window_extent(renderer)))

    Text.draw = recorded
    try:
        yield out
    finally:
        Text.draw = draw


def drawn_texts(fig: Any) -> list[tuple[Any, Any]]:
    """Draw ``fig`` on its canvas and return every drawn, non-empty text with its box.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    list of (matplotlib.text.Text, matplotlib.transforms.Bbox)
        Boxes in display pixels at the figure's dpi, in drawing order.
    """
    out: list = []
    with _recording(out):
        fig.canvas.draw()
    return out


def text_overlaps(fig: Any, tol: float = TOLERANCE_PX) -> list[tuple[str, str]]:
    """Pairs of drawn texts of ``fig`` whose boxes overlap (empty when the figure is clean).

    Returns
    -------
    list of (str, str)
        The two texts of each overlapping pair, as drawn.
    """
    texts = drawn_texts(fig)
    pairs = []
    for i, (ta, ba) in enumerate(texts):
        for tb, bb in texts[i + 1 :]:
            if ta is not tb and boxes_overlap(ba, bb, tol):
                pairs.append((ta.get_text(), tb.get_text()))
    return pairs


def printed_dpi(png: bytes, width_in: float) -> float:
    """Pixels per inch of a PNG printed ``width_in`` inches wide (from its header)."""
    import struct

    if png[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("png: not a PNG image")
    (width_px,) = struct.unpack(">I", png[16:20])
    return width_px / width_in
