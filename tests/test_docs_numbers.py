"""Numbers are derived, never typed: every family's blocks, its numbers file, and typed numbers.

- every generated block of README.md and docs/*.md is what its family's committed numbers file
  renders (:mod:`vqtam.report.docs_blocks`);
- no new measurement is typed outside a block: numbers with a unit (deg, mm, s, ms, us, %, x)
  outside blocks and code are counted per file against ``tests/data/typed_numbers.json``
  (the ones typed before the blocks existed, which may only go down) after the allow-list
  :data:`SETTINGS_AND_QUOTES` (settings and the paper's or an issue's figures, each with why);
- (slow) the deterministic numbers are a fresh run at this commit: the dense eights (one eight)
  and LASA (two shapes); the study's full run is in tests/test_study_docs.py.

Rewrite the baseline after converting a passage: ``python tests/test_docs_numbers.py``.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
import shutil
import sys
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vqtam.report.docs_blocks import (
    FAMILIES,
    check_docs,
    committed_numbers,
    doc_files,
    family_of,
    load_numbers,
    render,
    update_family,
)

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "tests" / "data" / "typed_numbers.json"

# ------------------------------------------------------------------ typed numbers
_FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.S | re.M)
_BLOCK = re.compile(r"<!-- vqtam:begin (?P<n>[\w:.-]+) -->.*?<!-- vqtam:end (?P=n) -->", re.S)
_INLINE = re.compile(r"`[^`\n]*`")
#: A number with a unit: 0.5 deg, 2 mm, 1.5 s, 3 ms, 1.02 us, 95 %, 6.5x (not 20 x 20, 3 seeds).
_MEASURE = re.compile(
    r"(?<![\w.])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"
    r"(?:\s?(?:deg|mm|ms|us|µs|s)\b|\s?%|x(?![\w\d]))"
)

#: Numbers with a unit that are settings or quotes, not measurements: value -> why.
SETTINGS_AND_QUOTES = {
    "1 ms": "the control tick at 1 kHz (a setting of every dense run)",
    "10 ms": "the via period of the dense runs (a setting)",
    "50 ms": "the dense eight's time between taught states (a setting)",
    "1 mm": "issue 18's LASA target: the final point within 1 mm (a threshold)",
    "5 mm": "the LASA 'reached target' threshold (vqtam.lfd.bench.REACHED_MM)",
    "0.5 deg": "the dense runs' velocity bound margin (a setting of the supervisor)",
    "1 deg": "the share-within-1-deg criterion of the generated crossings (a threshold)",
    "95 %": "confidence level of the study's intervals (a setting)",
    "40x": "issue 2's speed target for online training (the issue's figure)",
    "10x": "issue 2's speed target for the fast path (the issue's figure)",
    "4x": "issue 12's batch target against fastersom (the issue's figure)",
    "2x": "issue 12's target for the one-row calls (the issue's figure)",
}


def typed_numbers(text: str) -> list[str]:
    """The numbers with a unit of ``text`` outside generated blocks, code blocks and inline code
    (whitespace inside one collapsed), in order."""
    for pattern in (_BLOCK, _FENCE, _INLINE):
        text = pattern.sub("", text)
    return [re.sub(r"\s+", " ", m.group(0)) for m in _MEASURE.finditer(text)]


def typed_counts(root) -> dict[str, dict[str, int]]:
    """File -> value -> count of the typed measurements (the allow-list taken out)."""
    out = {}
    for path in doc_files(root):
        hits = [h for h in typed_numbers(path.read_text(encoding="utf-8"))]
        counts = Counter(h for h in hits if h not in SETTINGS_AND_QUOTES)
        out[path.relative_to(root).as_posix()] = dict(sorted(counts.items()))
    return out


def test_the_scanner_counts_measurements_and_skips_code_blocks_and_settings():
    text = (
        "NRMSE 0.25 deg at 6.5x real time, 95 % of 3 seeds on a 20 x 20 map, 12 s.\n"
        "`0.7 deg` inline\n```\nprint(1.5)  # -> 3 ms\n```\n"
        "<!-- vqtam:begin lfd:run -->\n42 mm\n<!-- vqtam:end lfd:run -->\n400\ndeg, 5x5 no\n"
    )
    assert typed_numbers(text) == ["0.25 deg", "6.5x", "95 %", "12 s", "400 deg"]


@given(
    value=st.floats(0, 1e4, allow_nan=False).map(lambda v: f"{v:.3g}"),
    unit=st.sampled_from([" deg", " mm", " s", " ms", " us", " %", "%", "x", "s"]),
    where=st.sampled_from(["prose", "fence", "inline", "block"]),
)
def test_a_number_with_a_unit_counts_only_in_prose(value, unit, where):
    if "e" in value:  # 1e+04: not written so in the docs
        return
    text = f"{value}{unit}"
    wrapped = {
        "prose": f"the arm moved {text} here.\n",
        "fence": f"```\nx = 1  # {text}\n```\n",
        "inline": f"see `{text}` here\n",
        "block": f"<!-- vqtam:begin perf:core -->\n{text}\n<!-- vqtam:end perf:core -->\n",
    }[where]
    assert typed_numbers(wrapped) == ([text] if where == "prose" else [])


def test_no_measurement_is_typed_outside_a_generated_block():
    """A new typed number fails here: put it in a block (docs/study.md, "Numbers in the docs"),
    or, if it is a setting or a quote, add it to SETTINGS_AND_QUOTES with the reason."""
    baseline = json.loads(BASELINE.read_text(encoding="utf-8"))
    now = typed_counts(ROOT)
    new, gone = [], []
    for name, counts in now.items():
        old = baseline.get(name, {})
        new += [
            f"{name}: {v!r} x{c - old.get(v, 0)}" for v, c in counts.items() if c > old.get(v, 0)
        ]
        gone += [f"{name}: {v!r}" for v, c in old.items() if counts.get(v, 0) < c]
    assert not new, "typed measurements outside generated blocks:\n" + "\n".join(new)
    assert not gone, (
        "typed numbers were converted (good): lower the baseline with "
        "`python tests/test_docs_numbers.py`:\n" + "\n".join(gone)
    )


def test_the_allow_list_is_small_and_every_entry_is_used_and_explained():
    assert len(SETTINGS_AND_QUOTES) <= 15
    used = Counter(h for p in doc_files(ROOT) for h in typed_numbers(p.read_text("utf-8")))
    for value, why in SETTINGS_AND_QUOTES.items():
        assert _MEASURE.fullmatch(value), value
        assert len(why) > 20 and used[value] > 0, value


# ------------------------------------------------------------------ the committed blocks
def test_every_generated_block_is_what_its_committed_numbers_render():
    assert check_docs(ROOT) == []


def test_every_family_has_blocks_in_the_docs_and_timings_carry_their_machine():
    text = "".join(p.read_text(encoding="utf-8") for p in doc_files(ROOT))
    names = re.findall(r"<!-- vqtam:begin ([\w:.-]+) -->", text)
    numbers = committed_numbers(ROOT)
    for family in FAMILIES.values():
        assert any(family_of(n) == family.name for n in names), family.name
        assert family.name in numbers, f"{family.numbers} is missing"
    for key in ("date", "cpus", "load_average", "processor"):
        assert key in numbers["lfd"]["timings"]
        for run in numbers["dense"]["runs"].values():
            assert key in run["timings"]
        for bench in numbers["perf"]["benchmarks"].values():
            assert key in bench["conditions"]
    for marker in ("lfd:headline", "dense:default.main", "dense:default.summary", "perf:core"):
        assert marker in names


def test_block_names_say_their_family_and_unknown_ones_are_refused():
    assert family_of("lfd:headline") == "lfd" and family_of("dense:default.main") == "dense"
    assert family_of("claims") == "study" and family_of("claim:C8") == "study"
    lfd = load_numbers(ROOT / FAMILIES["lfd"].numbers)
    with pytest.raises(ValueError, match="block must be one of"):
        render("lfd:nope", lfd)
    with pytest.raises(ValueError, match="run must be one of"):
        render("dense:nope.main", load_numbers(ROOT / FAMILIES["dense"].numbers))
    with pytest.raises(ValueError, match="benchmark must be one of"):
        render("perf:nope", load_numbers(ROOT / FAMILIES["perf"].numbers))


def _copy_docs(tmp_path: Path) -> Path:
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    shutil.copytree(ROOT / "docs", tmp_path / "docs", ignore=shutil.ignore_patterns("figures"))
    return tmp_path


def test_a_number_typed_into_a_block_is_found_and_update_family_repairs_it(tmp_path):
    root = _copy_docs(tmp_path)
    lfd_md = root / "docs" / "lfd.md"
    text = lfd_md.read_text(encoding="utf-8")
    row = next(ln for ln in text.splitlines() if ln.startswith("| ProMP |"))
    lfd_md.write_text(text.replace(row, row.replace("| ProMP |", "| ProMP (2.00 mm) |")))
    assert check_docs(root) == ["lfd.md: lfd:headline"]
    lfd = load_numbers(root / FAMILIES["lfd"].numbers)
    study_before = (root / "docs" / "study.md").read_text(encoding="utf-8")
    changed = update_family(root, "lfd", lfd)
    assert changed[0] == root / FAMILIES["lfd"].numbers and lfd_md in changed
    assert check_docs(root) == [] and lfd_md.read_text(encoding="utf-8") == text
    assert (root / "docs" / "study.md").read_text(encoding="utf-8") == study_before


def test_numbers_that_do_not_render_change_no_file(tmp_path):
    root = _copy_docs(tmp_path)
    before = {p: p.read_bytes() for p in (root / "docs").glob("*")}
    bad = {"runs": {"other": {}}}  # no run "default": the dense blocks cannot render
    with pytest.raises(ValueError, match="run must be one of"):
        update_family(root, "dense", bad)
    assert {p: p.read_bytes() for p in (root / "docs").glob("*")} == before


def test_a_measured_value_changes_the_rendered_table():
    lfd = load_numbers(ROOT / FAMILIES["lfd"].numbers)
    shape = lfd["shapes"][0]
    edited = json.loads(json.dumps(lfd))
    edited["per_shape"][shape]["promp"]["nrmse"] += 30.0
    assert render("lfd:headline", edited) != render("lfd:headline", lfd)
    dense = load_numbers(ROOT / FAMILIES["dense"].numbers)
    edited = json.loads(json.dumps(dense))
    row = next(r for r in edited["runs"]["default"]["tables"]["main"] if r["model"] == "llm-200")
    row["nrmse"] = 9.876
    assert "9.876" in render("dense:default.main", edited)
    assert "9.876" in render("dense:default.summary", edited)


# ------------------------------------------------------------------ the measuring commands
def test_bench_lfd_update_docs_is_refused_before_any_work_when_it_cannot_stand(tmp_path, capsys):
    from vqtam.cli import main

    assert main(["bench-lfd", "--quick", "--update-docs", str(ROOT), "--out", str(tmp_path)]) == 2
    assert "--update-docs rewrites the docs from the whole default" in capsys.readouterr().err
    assert main(["bench-lfd", "--update-docs", str(tmp_path), "--out", str(tmp_path / "r")]) == 2
    assert "--update-docs must name the repository root" in capsys.readouterr().err


@pytest.mark.slow  # a two-shape run and its report: about 25 s on the loaded machine
def test_bench_lfd_update_docs_writes_the_numbers_and_the_blocks(tmp_path, monkeypatch, capsys):
    import vqtam.lfd.bench as bench
    from vqtam.cli import main

    real = bench.run_benchmark

    def small(shapes, methods, *args, **kwargs):  # the CLI asks for all: two of each here
        return real(["Angle", "Sine"], ["lookup-table", "dmp"], *args, **kwargs)

    monkeypatch.setattr(bench, "run_benchmark", small)
    (tmp_path / "repo").mkdir()
    root = _copy_docs(tmp_path / "repo")
    out = tmp_path / "report"
    assert main(["bench-lfd", "--update-docs", str(root), "--out", str(out), "--no-progress"]) == 0
    numbers = load_numbers(root / FAMILIES["lfd"].numbers)
    assert numbers["shapes"] == ["Angle", "Sine"] and numbers["methods"] == ["lookup-table", "dmp"]
    assert numbers["command"].endswith(f"--update-docs {root}")
    assert numbers["timings"]["n_jobs"] >= 1 and "load_average" in numbers["timings"]
    lfd_md = (root / "docs" / "lfd.md").read_text(encoding="utf-8")
    assert "| DMP | time-indexed |" in lfd_md and "| ProMP |" not in lfd_md
    assert check_docs(root) == [] and "docs: rewrote" in capsys.readouterr().out


def test_the_dense_example_stores_its_run_and_keeps_the_others(tmp_path, capsys):
    root = _copy_docs(tmp_path)
    ex = _example("sim_dense_eight")
    argv = ["--eights", "vertical_gerono", "--paths", "jtraj", "--models", "llm-200"]
    assert ex.main([*argv, "--docs-run", "tiny", "--update-docs", str(root)]) == 0
    numbers = load_numbers(root / FAMILIES["dense"].numbers)
    committed = load_numbers(ROOT / FAMILIES["dense"].numbers)
    assert set(numbers["runs"]) == set(committed["runs"]) | {"tiny"}
    tiny = numbers["runs"]["tiny"]
    assert [r["mode"] for r in tiny["tables"]["main"]] == ["per_step", "via_points"]
    assert tiny["command"].endswith("--docs-run tiny --update-docs " + str(root))
    assert tiny["settings"]["torque_limits"] == "none" and tiny["timings"]["cpus"] >= 1
    assert "| vertical_gerono | jtraj | per_step | llm-200 | 16 | 400 |" in render(
        "dense:tiny.main", numbers
    )
    assert check_docs(root) == []  # the other runs' blocks are untouched


# ------------------------------------------------------------------ fresh runs (slow)
def _example(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _same(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is b
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


@pytest.mark.slow
def test_the_dense_numbers_are_a_fresh_run_of_one_eight_at_this_commit():
    from vqtam.robot.figures.dense_docs import DETERMINISTIC

    ex = _example("sim_dense_eight")
    run = load_numbers(ROOT / FAMILIES["dense"].numbers)["runs"]["default"]
    eight = run["tables"]["main"][0]["eight"]
    fresh = ex.run_tables(ex.parse_args(["--eights", eight]))["main"]
    committed = [r for r in run["tables"]["main"] if r["eight"] == eight]
    assert len(fresh) == len(committed) > 0
    for new, old in zip(fresh, committed, strict=True):
        new = {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in new.items()
        }
        for k in DETERMINISTIC:
            assert _same(new[k], old[k]), (k, new, old)


@pytest.mark.slow
def test_the_lasa_numbers_are_a_fresh_run_of_two_shapes_at_this_commit():
    from vqtam.lfd.bench import run_benchmark
    from vqtam.lfd.docs_numbers import numbers_of_result

    lfd = load_numbers(ROOT / FAMILIES["lfd"].numbers)
    shapes = ["Angle", "Sine"]
    fresh = numbers_of_result(run_benchmark(shapes, lfd["methods"], n_jobs=1), "x")
    for s in shapes:
        for m in lfd["methods"]:
            for k, v in lfd["per_shape"][s][m].items():
                assert _same(fresh["per_shape"][s][m][k], v), (s, m, k)


if __name__ == "__main__":  # rewrite the baseline of typed numbers (only ever lower it)
    BASELINE.write_text(json.dumps(typed_counts(ROOT), indent=1, sort_keys=True) + "\n")
    print(f"wrote {BASELINE}", file=sys.stderr)


def test_one_helper_renders_both_parametrised_families_and_names_a_bad_part():
    from vqtam.report.docs_blocks import machine_text, render_entry

    entries = {"a.b": {"x": 1}, "a": {"x": 2}}

    def parts(e):
        return {"": lambda: f"body {e['x']}", "run": lambda: "the run"}

    def footer(k, e):
        return f"from {k}"

    assert render_entry("f:a", entries, parts, footer, key="k") == "body 2\n\n*from a*\n"
    # the key keeps its dots when the part is split at the last one (dense run names)
    assert render_entry("f:a.b.run", entries, parts, footer, key="k", last_dot=True) == (
        "the run\n\n*from a.b*\n"
    )
    with pytest.raises(ValueError, match=r"block f:a.nope: part must be one of \['', 'run'\]"):
        render_entry("f:a.nope", entries, parts, footer, key="k")
    with pytest.raises(ValueError, match="table must be one of"):
        render("dense:default.nope", load_numbers(ROOT / FAMILIES["dense"].numbers))
    with pytest.raises(ValueError, match="part must be one of"):
        render("perf:core.nope", load_numbers(ROOT / FAMILIES["perf"].numbers))
    t = {"cpus": 2, "processor": "x86_64", "load_average": [1.5, 0.25, 0.0]}
    assert machine_text(t) == "2 CPUs (x86_64), load average 1.5/0.25/0 (1/5/15 min)"
    assert "load average - (" in machine_text({**t, "load_average": None})
