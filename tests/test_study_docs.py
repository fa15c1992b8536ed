"""The docs quote the run: generated blocks, the committed numbers, and a fresh full study."""

import copy
import json
from pathlib import Path

import pytest

from vqtam.study.claims.stability import (
    FRAGILE_BELOW,
    Stability,
    bootstrap_verdicts,
    resample_tables,
    stability_text,
)
from vqtam.study.report.docs_blocks import (
    DOCS_NUMBERS,
    check_docs,
    doc_files,
    load_numbers,
    numbers_of_run,
    render,
    update_docs,
    update_text,
)

ROOT = Path(__file__).resolve().parents[1]


def _numbers():
    return load_numbers(ROOT / DOCS_NUMBERS)


# ------------------------------------------------------------------ the committed blocks
def test_every_generated_block_of_the_docs_is_what_the_committed_numbers_render():
    assert check_docs(ROOT, _numbers()) == []


def test_the_readme_and_study_page_hold_the_generated_tables():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    study = (ROOT / "docs" / "study.md").read_text(encoding="utf-8")
    assert "<!-- vqtam:begin claims -->" in readme
    for name in ("study-headline", "claim:C8", "claim:C9"):
        assert f"<!-- vqtam:begin {name} -->" in study
    n = _numbers()
    ids = [c["id"] for c in n["claims"]]
    assert ids[:2] == ["C1", "C1p"] and "C9" in ids
    # every claim row of the README's table is the claim's own verdict and stability
    for c in n["claims"]:
        assert f"| {c['id']} | " in readme
        assert c["stability"]["n_resamples"] > 0


# ------------------------------------------------------------------ the renderer
def _tiny_numbers():
    return {
        "command": "x",
        "n_seeds": 2,
        "base_seed": 0,
        "claims": [
            {
                "id": "C1",
                "statement": "s | with a bar",
                "verdict": "partly",
                "reading": "r",
                "measured": "m",
                "details": "d",
                "protocol": "p",
                "stability": {
                    "share": 0.6,
                    "n_resamples": 10,
                    "counts": {"partly": 6, "reproduced": 4},
                    "fragile": True,
                    "flips_to": "reproduced",
                    "flip_reading": "why",
                },
            }
        ],
    }


def test_blocks_are_rewritten_between_their_markers_and_nothing_else():
    n = _tiny_numbers()
    text = "a\n<!-- vqtam:begin claims -->\nold 1.23\n<!-- vqtam:end claims -->\nb 4.56\n"
    new = update_text(text, n)
    assert new.startswith("a\n<!-- vqtam:begin claims -->\n| claim |") and new.endswith(
        "<!-- vqtam:end claims -->\nb 4.56\n"
    )
    assert "old 1.23" not in new and "s \\| with a bar" not in new  # README table: no statement
    assert update_text(new, n) == new  # idempotent
    assert "FRAGILE: 60% of 10 seed resamples; 40% give reproduced (why)" in new
    para = render("claim:C1", n)
    assert para.startswith("**C1 partly: r** (FRAGILE") and "Measured: m. d" in para


def test_unbalanced_or_unknown_blocks_are_refused():
    n = _tiny_numbers()
    with pytest.raises(ValueError, match="begin/end pairs"):
        update_text("<!-- vqtam:begin claims -->\nx\n", n)
    with pytest.raises(ValueError, match="block must be one of"):
        update_text("<!-- vqtam:begin nope -->\n<!-- vqtam:end nope -->\n", n)
    with pytest.raises(ValueError, match="no claim 'C42'"):
        render("claim:C42", n)


def test_update_docs_rewrites_files_and_check_docs_finds_a_typed_number(tmp_path):
    (tmp_path / "docs").mkdir()
    readme = tmp_path / "README.md"
    readme.write_text("<!-- vqtam:begin claims -->\n<!-- vqtam:end claims -->\n")
    (tmp_path / "docs" / "x.md").write_text("no blocks\n")
    n = _tiny_numbers()
    assert check_docs(tmp_path, n) == ["README.md: claims"]
    assert update_docs(tmp_path, n) == [readme]
    assert check_docs(tmp_path, n) == [] and update_docs(tmp_path, n) == []
    readme.write_text(readme.read_text().replace("| partly: r |", "| partly: r (typed 0.51) |"))
    assert check_docs(tmp_path, n) == ["README.md: claims"]
    assert [p.name for p in doc_files(tmp_path)] == ["README.md", "x.md"]


# ------------------------------------------------------------------ stability
def test_stability_text_marks_fragile_verdicts_with_what_flips_them():
    assert (
        stability_text(Stability(1.0, 50, {"partly": 50})) == "stable: 100% of 50 seed resamples"
    )
    st = Stability(0.7, 10, {"partly": 7, "not reproduced": 3}, True, "not reproduced", "w")
    assert stability_text(st) == ("FRAGILE: 70% of 10 seed resamples; 30% give not reproduced (w)")
    assert FRAGILE_BELOW == 0.8
    d = st.as_dict() | {"second_seed_set": {"base_seed": 1, "verdict": "partly", "same": True}}
    assert stability_text(d).endswith("second seed set (base seed 1): same verdict")


def test_a_resample_keeps_runs_whole_and_pairs_paired():
    import numpy as np

    tables = {
        "E2": [
            {"eight": e, "seed": s, "memory": m, "v": 10 * s + m}
            for e in ("a", "b")
            for s in range(3)
            for m in (1, 2)
        ],
        "E4": [{"eight": e, "seed": s, "x": s} for e in ("a", "b") for s in range(3)],
        "E7": [{"eight": "a", "seed": 0, "fit_s": 1.0}],
    }
    out = resample_tables(tables, np.random.default_rng(0))
    assert "E7" not in out  # feeds no verdict
    for e in ("a", "b"):
        rows = [r for r in out["E2"] if r["eight"] == e]
        assert sorted({r["seed"] for r in rows}) == [0, 1, 2] and len(rows) == 6
        for j in range(3):  # slot j holds one drawn seed's two memories, paired
            pair = sorted((r["memory"], r["v"]) for r in rows if r["seed"] == j)
            assert [m for m, _ in pair] == [1, 2] and pair[1][1] - pair[0][1] == 1
            # the same draw in every table of the eight (same seed set)
            drawn = (pair[0][1] - 1) // 10
            assert [r["x"] for r in out["E4"] if r["eight"] == e and r["seed"] == j] == [drawn]


def test_a_verdict_that_rests_on_one_seed_is_fragile(tiny_study):
    from vqtam.study import evaluate_claims

    def one_seed_lucky(r):
        if r["memory"] == 1 and r["seed"] == 0:
            r.update(whole_eight=True, in_order=7, in_sequence=True)
        return r

    edited = copy.copy(tiny_study)
    edited.tables = dict(tiny_study.tables)
    edited.tables["E2"] = [one_seed_lucky(dict(r)) for r in tiny_study.tables["E2"]]
    claims = evaluate_claims(edited)
    st = bootstrap_verdicts(edited, claims, 40)
    c1 = next(c for c in claims if c.id == "C1")
    # 4 of 8 runs in sequence at chance 1/4 (8 setpoints: 2 crossings): whether the resample
    # holds seed 0 once or twice decides
    assert 0 < st["C1"].share < 1 and st["C1"].flips_to and st["C1"].n_resamples == 40
    assert st["C1"].counts[c1.verdict] == round(st["C1"].share * 40)
    assert bootstrap_verdicts(edited, claims, 0)["C1"].share == 1.0


def test_a_second_seed_set_is_recorded_beside_the_bootstrap():
    from vqtam.study.claims import Claim
    from vqtam.study.claims.stability import mark_second_seed_set

    def claim(cid, verdict):
        return Claim(cid, "s", "x", "E", "rule", "m", verdict)

    mine = [claim("C1", "partly"), claim("C5", "reproduced")]
    mine[0].stability = Stability(1.0, 5, {"partly": 5}).as_dict()
    mark_second_seed_set(mine, 1, [claim("C1", "partly"), claim("C5", "partly")])
    assert mine[0].stability["second_seed_set"] == {
        "base_seed": 1,
        "verdict": "partly",
        "same": True,
    }
    assert not mine[1].stability["second_seed_set"]["same"]
    assert stability_text(mine[1].stability) == (
        "stability not measured; second seed set (base seed 1): partly"
    )
    assert stability_text(mine[0].stability).endswith("(base seed 1): same verdict")


# ------------------------------------------------------------------ the CLI
def test_update_docs_is_refused_before_any_work_when_it_cannot_stand(tmp_path, capsys):
    from vqtam.cli import main

    assert main(["paper", "--quick", "--update-docs", str(ROOT), "--out", str(tmp_path)]) == 2
    assert "--update-docs rewrites the docs from the full default study" in capsys.readouterr().err
    assert main(["paper", "--update-docs", str(tmp_path), "--out", str(tmp_path / "r")]) == 2
    assert "--update-docs must name the repository root" in capsys.readouterr().err


# ------------------------------------------------------------------ a fresh full study
@pytest.fixture(scope="session")
def full_study_numbers(tmp_path_factory):
    from vqtam.study import StudySettings, run_study

    result = run_study(StudySettings.default(), n_jobs=2)
    out = numbers_of_run(result)
    (tmp_path_factory.mktemp("full") / "study_numbers.json").write_text(json.dumps(out))
    return out


@pytest.mark.slow
def test_the_committed_numbers_are_a_fresh_full_study_at_this_commit(full_study_numbers):
    fresh = json.loads(json.dumps(full_study_numbers))  # as JSON would store it
    committed = _numbers()
    assert [c["id"] for c in fresh["claims"]] == [c["id"] for c in committed["claims"]]
    for new, old in zip(fresh["claims"], committed["claims"], strict=True):
        assert new == old, f"{new['id']}: the docs differ from the run; vqtam paper --update-docs"
    assert fresh == committed
