"""What a report holds: sections of text, tables (with readable headers) and figures."""

from __future__ import annotations

import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

#: Tables longer than this are shown folded unless told otherwise (``Table.fold``).
FOLD_ROWS = 8

#: Units by column-name suffix, longest first, as shown in a header.
_UNITS = (
    ("_deg2", "deg²"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_pct", "%"),
    ("_mm", "mm"),
    ("_kg", "kg"),
    ("_ms", "ms"),
    ("_us", "µs"),
    ("_s", "s"),
    ("_m", "m"),
)

#: Words written differently in a header.
_WORDS = {
    "nrmse": "NRMSE",
    "ci95": "± 95 % CI",
    "std": "SD",
    "n": "n",
    "dtw": "DTW",
    "llm": "LLM",
    "ksom": "KSOM",
    "cth": "CTH",
    "ee": "end-effector",
    "p": "p",
    "id": "ID",
}


def counted(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless n is 1 (regular plurals: ``noun + "s"``).

    >>> counted(1, "seed"), counted(20, "seed"), counted(0, "plane")
    ('1 seed', '20 seeds', '0 planes')
    """
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def column_label(name: str) -> str:
    """A readable header for a column name: words, an interval, a unit in parentheses.

    >>> column_label("nrmse_measured_ci95_deg")
    'NRMSE measured, ± 95 % CI (deg)'
    >>> column_label("whole_eight_pct"), column_label("variance_deg2"), column_label("memory")
    ('whole eight (%)', 'variance (deg²)', 'memory')
    """
    if not isinstance(name, str) or not re.fullmatch(r"[a-z0-9_]+", name):
        return str(name)  # already written for a reader
    base, unit = name, ""
    for suffix, shown in _UNITS:
        if base.endswith(suffix) and len(base) > len(suffix):
            base, unit = base[: -len(suffix)], shown
            break
    words = [_WORDS.get(w, w) for w in base.split("_") if w]
    text = ""
    for w in words:
        text += (", " if w == _WORDS["ci95"] and text else " " if text else "") + w
    return f"{text} ({unit})" if unit else text


def _check_name(name: str, what: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name) or name.endswith((".", "-")):
        raise ValueError(
            f"{what} name must be a file-name-safe string (letters, digits, '_', '-', '.'; "
            f"starting with a letter or digit), got {name!r}"
        )
    return name


@dataclass
class Table:
    """A table: a name (file name of its CSV), rows, and an optional caption.

    Parameters
    ----------
    name : str
        File-name-safe; the CSV is ``tables/NAME.csv`` and the JSON key is NAME.
    rows : sequence of dict, or sequence of sequence
        Dicts (the columns are their keys, in first-seen order) or plain rows with
        ``columns`` given.
    caption : str, optional
        Shown above the table (Markdown subset).
    columns : sequence of str, optional
        Column order (required for plain rows; selects and orders dict keys).
    float_format : str, default="{:.3g}"
        How floats are shown in HTML and Markdown (CSV and JSON keep full precision).
    show : bool, default=True
        False: a data table, written to CSV and JSON but shown in the page only as one line
        naming its file (for per-run records too long to read).
    labels : mapping of str to str, optional
        Headers shown to a reader, by column name; columns not named get
        :func:`column_label` (``nrmse_measured_ci95_deg`` -> "NRMSE measured, ± 95 % CI
        (deg)"), in the HTML and Markdown; the CSV and JSON keep the column names.
    fold : bool, optional
        Show the table folded (an HTML ``<details>`` box the reader opens). Default: fold
        tables of more than :data:`FOLD_ROWS` rows.
    """

    name: str
    rows: Sequence[Any]
    caption: str = ""
    columns: Sequence[str] | None = None
    float_format: str = "{:.3g}"
    show: bool = True
    labels: Mapping[str, str] | None = None
    fold: bool | None = None

    def header(self, column: str) -> str:
        """The header a reader sees for ``column``."""
        if self.labels and column in self.labels:
            return self.labels[column]
        return column_label(column)

    def folded(self, n_rows: int) -> bool:
        """Whether the HTML page shows this table folded."""
        return self.fold if self.fold is not None else n_rows > FOLD_ROWS

    def normalised(self) -> tuple[list[str], list[list[Any]]]:
        """(columns, rows as lists) whatever form the rows were given in."""
        rows = list(self.rows)
        if rows and isinstance(rows[0], Mapping):
            cols = list(self.columns or [])
            if not cols:
                for r in rows:
                    cols.extend(k for k in r if k not in cols)
            return cols, [[r.get(c, "") for c in cols] for r in rows]
        if self.columns is None:
            raise ValueError(f"table {self.name!r}: plain rows need columns=[...]")
        cols = list(self.columns)
        out = [list(r) for r in rows]
        for i, r in enumerate(out):
            if len(r) != len(cols):
                raise ValueError(
                    f"table {self.name!r}: row {i} has {len(r)} cells, expected {len(cols)}"
                )
        return cols, out

    def cell(self, value: Any) -> str:
        """A cell as shown to a reader."""
        if isinstance(value, bool | np.bool_):
            return "yes" if value else "no"
        if isinstance(value, float | np.floating):
            v = float(value)
            return "–" if math.isnan(v) else self.float_format.format(v)
        return str(value)


@dataclass
class Figure:
    """A matplotlib figure with a name (file name of its PNG) and a caption.

    Parameters
    ----------
    name : str
        File-name-safe; written to ``figures/NAME.png``.
    figure : matplotlib.figure.Figure, or bytes
        The figure, or a PNG already rendered (e.g. in a worker process).
    caption : str, optional
    dpi : int, default=110
    """

    name: str
    figure: Any
    caption: str = ""
    dpi: int = 110

    def png(self) -> bytes:
        """The figure rendered once as PNG bytes (given bytes are returned as they are)."""
        if isinstance(self.figure, bytes | bytearray):
            if not bytes(self.figure[:8]) == b"\x89PNG\r\n\x1a\n":
                raise ValueError(f"figure {self.name!r}: the bytes given are not a PNG image")
            return bytes(self.figure)
        buf = io.BytesIO()
        self.figure.savefig(buf, format="png", dpi=self.dpi, bbox_inches="tight")
        return buf.getvalue()


@dataclass
class Section:
    """A titled part of the report: text, then items (str, :class:`Table`, :class:`Figure`)."""

    title: str
    text: str = ""
    items: list[Any] = field(default_factory=list)
