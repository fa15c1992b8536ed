"""The generic report writer: self-contained HTML, every artefact, atomic replacement."""

import base64
import csv
import io
import json
import re

import numpy as np
import pytest
from matplotlib.figure import Figure as MplFigure

from vqtam.report import MARKER, Figure, Section, Table, markdown_to_html, write_report


def _figure(k):
    fig = MplFigure(figsize=(2, 1.5))
    ax = fig.subplots()
    ax.plot(np.arange(5), np.arange(5) ** k)
    return fig


def _sections(n_figures=3, note="first"):
    table = Table(
        "scores",
        [{"method": "a", "error": 0.5, "ok": True}, {"method": "b", "error": float("nan")}],
        caption="Scores",
    )
    plain = Table("plain", [[1, 2.25], [3, 4.0]], columns=["x", "y"])
    figs = [Figure(f"fig{k}", _figure(k), caption=f"Figure {k}") for k in range(n_figures)]
    return [
        Section("Results", f"The **{note}** run; see `tables/`.", [table, *figs]),
        Section("More", "- one\n- two", [plain]),
    ]


def _leftovers(parent):
    return [p.name for p in parent.iterdir() if p.name.startswith(".")]


def test_writes_every_artefact_and_the_html_embeds_every_figure(tmp_path):
    out = write_report(tmp_path / "rep", "A <title>", _sections(), numbers={"x": np.float64(2)})
    page = (out / "report.html").read_text()
    images = re.findall(r'<img alt="[^"]*" src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == 3
    for k, data in enumerate(images):
        png = (out / "figures" / f"fig{k}.png").read_bytes()
        assert png.startswith(b"\x89PNG") and base64.b64decode(data) == png
    # self-contained: nothing is fetched from anywhere
    assert not re.search(r"(src|href)=\"(?!data:)", page)
    assert "http" not in page.replace("data:image", "")
    assert "A &lt;title&gt;" in page and "<strong>first</strong>" in page
    md = (out / "report.md").read_text()
    assert md.count("](figures/fig") == 3 and "| method | error | ok |" in md
    with open(out / "tables" / "plain.csv", newline="") as fh:
        assert list(csv.reader(fh)) == [["x", "y"], ["1", "2.25"], ["3", "4.0"]]
    data = json.loads((out / "numbers.json").read_text())
    assert data["numbers"] == {"x": 2.0}
    assert data["tables"]["scores"][1]["error"] is None  # NaN -> null, valid JSON
    with open(out / "tables" / "scores.csv", newline="") as fh:
        assert list(csv.reader(fh))[2][:2] == ["b", ""]  # NaN -> an empty cell, not "nan"
    assert (out / MARKER).exists()
    assert _leftovers(tmp_path) == []


class _Interrupt:
    """A matplotlib-like figure whose rendering is interrupted (Ctrl-C)."""

    def savefig(self, *args, **kwargs):
        raise KeyboardInterrupt


def test_an_interrupted_run_leaves_the_previous_report_intact(tmp_path):
    out = write_report(tmp_path / "rep", "Old", _sections(note="old"))
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    sections = _sections(note="new")
    sections[0].items.insert(2, Figure("broken", _Interrupt()))
    with pytest.raises(KeyboardInterrupt):
        write_report(out, "New", sections)
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert _leftovers(tmp_path) == []  # no half-written folder next to it


def test_a_new_report_replaces_the_old_one_only_when_complete(tmp_path):
    out = write_report(tmp_path / "rep", "Old", _sections(n_figures=3, note="old"))
    write_report(out, "New", _sections(n_figures=1, note="new"))
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["fig0.png"]
    assert "<strong>new</strong>" in (out / "report.html").read_text()
    assert _leftovers(tmp_path) == []


def test_refuses_to_replace_a_folder_that_is_not_a_report(tmp_path):
    precious = tmp_path / "home"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    with pytest.raises(ValueError, match="holds no report written by vqtam"):
        write_report(precious, "T", _sections(1))
    assert (precious / "thesis.tex").read_text() == "years of work"
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        write_report(tmp_path / "file", "T", _sections(1))


def test_unwritable_location_is_a_clear_oserror(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError, match="cannot write in"):
        write_report(tmp_path / "file" / "rep", "T", _sections(1))


def test_bad_items_and_names(tmp_path):
    with pytest.raises(ValueError, match="file-name-safe"):
        write_report(tmp_path / "r", "T", [Section("S", items=[Table("../x", [{"a": 1}])])])
    with pytest.raises(ValueError, match="two tables are named 't'"):
        write_report(tmp_path / "r", "T", [Section("S", items=[Table("t", []), Table("t", [])])])
    with pytest.raises(TypeError, match="items must be str, Table or Figure"):
        write_report(tmp_path / "r", "T", [Section("S", items=[42])])
    with pytest.raises(ValueError, match="row 0 has 1 cells, expected 2"):
        write_report(tmp_path / "r", "T", [Section("S", items=[Table("t", [[1]], columns="ab")])])
    assert _leftovers(tmp_path) == []


def test_markdown_subset_escapes_html():
    page = markdown_to_html("# Head\n\nA <script>x</script> **b** and `c<d`\n\n- i\n- j")
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "<h3>Head</h3>" in page and "<code>c&lt;d</code>" in page
    assert "<ul><li>i</li><li>j</li></ul>" in page


def test_a_data_table_is_written_but_not_shown(tmp_path):
    rows = [{"run": k, "value": k / 3} for k in range(50)]
    data = Table("records", rows, caption="Per-run records", show=False)
    out = write_report(tmp_path / "rep", "Data", [Section("Raw", "", [data])])
    page = (out / "report.html").read_text()
    assert "<table>" not in page
    assert "Per-run records: 50 rows x 2 columns" in page and "tables/records.csv" in page
    with open(out / "tables" / "records.csv", newline="") as fh:
        assert len(list(csv.reader(fh))) == 51
    assert len(json.loads((out / "numbers.json").read_text())["tables"]["records"]) == 50
    assert "Per-run records: 50 rows" in (out / "report.md").read_text()


def test_a_figure_given_as_png_bytes_is_embedded_as_it_is(tmp_path):
    buf = io.BytesIO()
    _figure(1).savefig(buf, format="png")
    png = buf.getvalue()
    out = write_report(tmp_path / "rep", "Bytes", [Section("S", "", [Figure("pre", png)])])
    assert (out / "figures" / "pre.png").read_bytes() == png
    assert base64.b64encode(png).decode() in (out / "report.html").read_text()
    with pytest.raises(ValueError, match="not a PNG"):
        write_report(tmp_path / "bad", "Bytes", [Section("S", "", [Figure("x", b"GIF89a..")])])
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize(
    ("name", "shown"),
    [
        ("nrmse_measured_ci95_deg", "NRMSE measured, ± 95 % CI (deg)"),
        ("whole_eight_pct", "whole eight (%)"),
        ("variance_deg2", "variance (deg²)"),
        ("wall_s", "wall (s)"),
        ("memory", "memory"),
        ("s", "s"),  # a bare unit suffix is a name, not a unit
        ("the paper says", "the paper says"),  # already written for a reader
    ],
)
def test_column_names_become_readable_headers_with_units(name, shown):
    from vqtam.report import column_label

    assert column_label(name) == shown


def test_headers_are_readable_in_the_page_and_names_stay_in_the_csv(tmp_path):
    rows = [{"nrmse_setpoints_deg": 0.5, "whole_eight_pct": 100.0}]
    table = Table("t", rows, labels={"whole_eight_pct": "whole eight reproduced (%)"})
    out = write_report(tmp_path / "r", "T", [Section("S", "", [table])])
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "NRMSE setpoints (deg)</th>" in page and "whole eight reproduced (%)</th>" in page
    assert ">nrmse_setpoints_deg<" not in page
    assert (out / "tables" / "t.csv").read_text().splitlines()[0] == (
        "nrmse_setpoints_deg,whole_eight_pct"
    )
    assert "| NRMSE setpoints (deg) |" in (out / "report.md").read_text(encoding="utf-8")


def test_long_tables_are_folded_short_ones_open_and_fold_can_be_forced(tmp_path):
    from vqtam.report import FOLD_ROWS

    at = Table("at", [{"x": k} for k in range(FOLD_ROWS)], caption="at the limit")
    over = Table("over", [{"x": k} for k in range(FOLD_ROWS + 1)], caption="over it")
    forced = Table("forced", [{"x": 1}], caption="forced", fold=True)
    kept = Table("kept", [{"x": k} for k in range(50)], caption="kept open", fold=False)
    out = write_report(tmp_path / "r", "T", [Section("S", "", [at, over, forced, kept])])
    page = (out / "report.html").read_text(encoding="utf-8")
    summaries = re.findall(r"<summary>(.*?)</summary>", page)
    assert summaries == [f"over it ({FOLD_ROWS + 1} rows)", "forced (1 rows)"]
    assert "<caption>at the limit</caption>" in page and "<caption>kept open</caption>" in page


def test_long_text_that_starts_with_a_digit_wraps_and_numbers_stay_on_one_line():
    from vqtam.report.render import _td

    assert _td("0.25") == '<td class="n">0.25</td>'
    assert 'class="n"' not in _td("6 of 6 judged conditions pass; dynamic: nominal 100 %")


def test_headings_in_text_are_larger_than_the_body():
    from vqtam.report.render import _CSS

    sizes = dict(re.findall(r"(h[1-6])\{font-size:([\d.]+)rem", _CSS))
    assert set(sizes) >= {"h1", "h2", "h3", "h4"}
    assert all(float(v) >= 1.0 for v in sizes.values())
    assert "<h3>" in markdown_to_html("# A claim")


def test_every_table_scrolls_sideways_and_may_use_the_margin_of_a_wide_window(tmp_path):
    """A table wider than the text column (the study's pooled tables: about 1,230 px) reaches
    into the page's margin and, past it, scrolls inside its own box instead of being cut."""
    from vqtam.report.render import _CSS

    wide = Table("wide", [{f"column number {k}": 1.0 + k for k in range(30)}], caption="wide")
    out = write_report(tmp_path / "r", "T", [Section("S", "", [wide, _sections()[1].items[0]])])
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count("<table>") == 2
    assert page.count('<div class="table-wrap"><table>') == 2  # every table is wrapped
    rule = re.search(r"\.table-wrap\{([^}]*)\}", _CSS).group(1)
    assert "overflow-x:auto" in rule and "width:max-content" in rule
    # in a 1,400 px window the box may be (1400 - 1152) / 2 - 32 = 92 px wider than the column
    assert "max-width:calc(100% + max(0px, (100vw - 72rem) / 2 - 2rem))" in rule
    assert "max-width:72rem" in _CSS
