"""The study's report: HTML that embeds every figure, Markdown, tables, claims, numbers."""

import json
import re

from vqtam.study.report.write import FIGURES, headline_rows, raw_tables, write_study_report


def test_the_report_embeds_every_figure_and_states_every_claim(tiny_study, tmp_path):
    out = tmp_path / "report"
    path, claims, timings = write_study_report(
        out, tiny_study, command="vqtam paper --quick", timings={"trials": 1.0}
    )
    assert path == out
    page = (out / "report.html").read_text()
    images = re.findall(r'<img alt="[^"]*" src="data:image/png;base64,', page)
    assert len(images) == len(FIGURES) == 14
    assert not re.search(r"(src|href)=\"(?!data:)", page)  # self-contained
    for name in FIGURES:
        assert (out / "figures" / f"{name}.png").read_bytes().startswith(b"\x89PNG")
    for c in claims:
        assert f"{c.id}: {c.verdict}" in page
    assert "vqtam paper --quick" in page and "What we did not reproduce" in page
    md = (out / "report.md").read_text()
    assert md.count("](figures/") == 14
    assert "| claim | the paper says | measured | verdict | stability | holds under |" in md
    assert "**Stability**: stable: " in md or "**Stability**: FRAGILE: " in md
    data = json.loads((out / "numbers.json").read_text())
    assert [c["id"] for c in data["numbers"]["claims"]] == [c.id for c in claims]
    assert "share" in data["numbers"]["claims"][0]["stability"]
    assert data["numbers"]["settings"]["n_seeds"] == 2
    assert "runs_E3" in data["tables"] and "nrmse_setpoints_deg" in data["tables"]["runs_E3"][0]
    for name in ("headline", "e3_noise", "e7_costs", "runs_E2", "versions"):
        assert (out / "tables" / f"{name}.csv").exists()
    assert timings["trials"] == 1.0 and timings["report (write)"] > 0
    # the budget table shows the report's own work beside the trials'
    assert "| report: figures |" in md and "| report: verdict stability |" in md
    assert timings["verdict stability and figures"] > 0 and "claims" in timings


def test_headline_and_raw_tables(tiny_study):
    from vqtam.study import evaluate_claims

    rows = headline_rows(evaluate_claims(tiny_study))
    assert list(rows[0]) == [
        "claim",
        "the paper says",
        "measured",
        "verdict",
        "stability",
        "holds under",
    ]
    raw = {t.name: t for t in raw_tables(tiny_study)}
    e5 = raw["runs_E5"].rows[0]
    assert "desired_deg" in e5 and "desired" not in e5 and not raw["runs_E5"].show
