"""The LASA report: table, verdicts computed from the numbers, one grid per method."""

import json

import pytest

from vqtam.lfd.bench import run_benchmark
from vqtam.lfd.report import build_sections, headline, write_lfd_report


@pytest.fixture
def result(ghost_method):
    return run_benchmark(
        ["Angle", "Line"], ["vqtam", "dmp", ghost_method], n_jobs=1, progress=False
    )


def test_report_has_the_table_the_figures_and_names_what_was_skipped(result, tmp_path):
    out = write_lfd_report(tmp_path / "lfd", result, command="vqtam bench-lfd --quick")
    page = (out / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') == 3  # spread + one grid per method
    assert {p.name for p in (out / "figures").iterdir()} == {
        "spread.png",
        "grid_vqtam.png",
        "grid_dmp.png",
    }
    assert "ghost" in page and "not available" in page
    assert "vqtam bench-lfd --quick" in page
    data = json.loads((out / "numbers.json").read_text())
    assert [r["method"] for r in data["tables"]["summary"]] == ["vqtam", "dmp"]
    assert data["numbers"]["shapes"] == ["Angle", "Line"]
    assert (out / "tables" / "per_shape.csv").read_text().count("\n") == 1 + 2 * 2


def test_the_verdict_is_computed_from_the_numbers(result):
    text = build_sections(result)[0].text
    wins = int((result.values("vqtam", "nrmse") < result.values("dmp", "nrmse")).sum())
    assert f"VQTAM has the lower NRMSE on {wins} of 2 shapes" in text
    assert "Ranking by mean NRMSE" in text
    rows = headline(result)
    assert rows[0]["method"] == "VQTAM" and "±" in rows[0]["nrmse (mm)"]


def test_a_grid_is_one_axes_with_one_line_per_kind_of_curve(result):
    """The report is written in seconds (issue 18): a grid of every shape is one Axes with a
    handful of lines (training, held-out, reproduction, starts, scale bars), not 30 Axes
    of 11 lines each, and it is drawn once (no tight bounding box)."""
    from vqtam.lfd.report import _grid_figure

    fig = _grid_figure(result, "vqtam", 0)
    assert len(fig.axes) == 1
    assert len(fig.axes[0].lines) == 5


def test_write_reports_progress_per_figure(result, tmp_path, capsys):
    write_lfd_report(tmp_path / "lfd", result, progress=True)
    err = capsys.readouterr().err
    assert "LASA report" in err and "3/3" in err
