"""A report writer shared by the studies: one folder with HTML, Markdown, PNG, CSV and JSON.

A report is a title and a list of :class:`Section` s; a section holds text (a small Markdown
subset: paragraphs, ``#``-headings, ``- `` lists, ``**bold**``, ``*italic*``, ```code```) and
items: more text, :class:`Table` s and :class:`Figure` s (matplotlib). :func:`write_report`
turns it into::

    DIR/report.html        self-contained: CSS inline, figures embedded as base64 PNG;
                           opens offline, loads nothing from anywhere
    DIR/report.md          the same text; figures referenced as figures/NAME.png
    DIR/figures/NAME.png   every figure
    DIR/tables/NAME.csv    every table, full precision
    DIR/numbers.json       every table and the extra numbers given, machine-readable

The whole folder appears at once or not at all: it is written into a temporary folder next to
DIR, then swapped with DIR in one atomic exchange (Linux ``renameat2(RENAME_EXCHANGE)``), so
there is no moment without a DIR: a kill at any point leaves the old report or the complete
new one. Where the exchange is not available the old report is first moved aside to
``.DIR.old-PID-*``; a crash in between is repaired by the next run (:func:`recover`), which
moves it back. A DIR that exists and is not a report written here (no marker file) is never
replaced. Only the files a report lists in its marker (its manifest) are ever deleted: a file
that another program wrote into DIR, before or during the run, is moved into the new report
folder (or, if its name is taken, kept in ``DIR.kept-STAMP``) and named in a warning. Left-over
temporary folders of runs that were killed are cleaned the same way by the next run.

Example
-------
>>> import tempfile, pathlib
>>> from vqtam.report import Section, Table, write_report
>>> out = pathlib.Path(tempfile.mkdtemp()) / "demo"
>>> table = Table("scores", [{"method": "a", "error": 0.5}, {"method": "b", "error": 1.25}])
>>> path = write_report(out, "Demo", [Section("Results", "Lower is **better**.", [table])])
>>> sorted(p.name for p in path.iterdir())
['.vqtam-report', 'figures', 'numbers.json', 'report.html', 'report.md', 'tables']
"""

from __future__ import annotations

from .content import FOLD_ROWS, Figure, Section, Table, column_label, counted
from .folder import MARKER, check_out_dir, recover, write_report
from .render import markdown_to_html

__all__ = [
    "FOLD_ROWS",
    "MARKER",
    "Figure",
    "Section",
    "Table",
    "check_out_dir",
    "column_label",
    "counted",
    "markdown_to_html",
    "recover",
    "write_report",
]
