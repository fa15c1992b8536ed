"""The report's figures and verdict stability as tasks: the same answers as in one process.

:mod:`vqtam.study.report.render` draws each figure and runs each part of the bootstrap as its
own task on the study's workers; these tests check that the parts add up to the whole
bootstrap, that the parts cover every resample once, that the figures' label placement's cover
arithmetic is the pairwise check it replaced, and (slow) that a report written with two jobs
is the one written with one.
"""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vqtam.study import evaluate_claims
from vqtam.study.claims.stability import bootstrap_verdicts, resample_verdicts
from vqtam.study.report import render
from vqtam.study.report.figure_check import boxes_overlap
from vqtam.study.report.figures_paths import _covers


def _as_dicts(stabilities):
    return {k: v.as_dict() for k, v in stabilities.items()}


def test_parts_of_the_bootstrap_merge_to_the_whole(tiny_study):
    claims = evaluate_claims(tiny_study)
    observed = {c.id: c.verdict for c in claims}
    whole = bootstrap_verdicts(tiny_study, claims, 7)
    tally = resample_verdicts(tiny_study, observed, range(0))
    for a, b in ((0, 2), (2, 3), (3, 7)):
        tally = tally.merge(resample_verdicts(tiny_study, observed, range(a, b)))
    merged = tally.stabilities(observed)
    assert _as_dicts(merged) == _as_dicts(whole)
    # the counts keep the order in which the verdicts were first seen (ties of most_common)
    assert [list(merged[k].counts) for k in merged] == [list(whole[k].counts) for k in whole]
    assert {v.n_resamples for v in merged.values()} == {7}


def test_no_resample_gives_every_verdict_share_one(tiny_study):
    claims = evaluate_claims(tiny_study)
    observed = {c.id: c.verdict for c in claims}
    empty = resample_verdicts(tiny_study, observed, range(0)).stabilities(observed)
    assert _as_dicts(empty) == _as_dicts(bootstrap_verdicts(tiny_study, claims, 0))


@given(n=st.integers(0, 400), seeds=st.integers(1, 60))
@settings(max_examples=60, deadline=None)
def test_parts_cover_every_resample_once_in_order(n, seeds):
    parts = render._parts(n, seeds)
    assert [i for a, b in parts for i in range(a, b)] == list(range(n))
    assert all(b > a for a, b in parts)
    if n:  # about PART_CPU_S each: never one part per resample unless each is that long
        cpu = n * seeds * render.RESAMPLE_CPU_S_PER_SEED
        assert len(parts) == max(1, min(n, round(cpu / render.PART_CPU_S)))


def _loop_cover(box, taken):
    """The placement's old arithmetic: one Python loop over the taken boxes per candidate."""
    from matplotlib.transforms import Bbox

    a = Bbox.from_extents(*box)
    total = 0.0
    for t in taken:
        b = Bbox.from_extents(*t)
        if boxes_overlap(a, b):
            total += max(0.0, min(a.x1, b.x1) - max(a.x0, b.x0)) * max(
                0.0, min(a.y1, b.y1) - max(a.y0, b.y0)
            )
    return total


_box = st.tuples(st.floats(0, 100), st.floats(0, 100), st.floats(0.0, 30), st.floats(0.0, 30)).map(
    lambda t: (t[0], t[1], t[0] + t[2], t[1] + t[3])
)


@given(boxes=st.lists(_box, min_size=1, max_size=6), taken=st.lists(_box, max_size=25))
@settings(max_examples=80, deadline=None)
def test_covers_is_the_pairwise_loop(boxes, taken):
    got = _covers(np.array(boxes, dtype=float), np.array(taken, dtype=float).reshape(-1, 4))
    want = [_loop_cover(b, taken) for b in boxes]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    assert [g == 0.0 for g in got] == [w == 0.0 for w in want]  # free means free


@pytest.mark.slow
def test_a_report_written_with_two_jobs_is_the_one_written_with_one(tiny_study, tmp_path):
    from vqtam.study import write_study_report

    pages = {}
    for jobs in (1, 2):
        out = tmp_path / f"jobs{jobs}"
        write_study_report(out, tiny_study, command="vqtam paper", n_jobs=jobs)
        data = json.loads((out / "numbers.json").read_text())
        figures = {p.name: p.read_bytes() for p in sorted((out / "figures").iterdir())}
        timings = [r["part"] for r in data["tables"]["timings"]]
        rows = {r["experiment"] for r in data["tables"]["budget"]}
        pages[jobs] = (data["numbers"]["claims"], figures, timings)
        assert {render.FIGURES_ROW, render.STABILITY_ROW} <= rows  # the report's own tasks
    assert pages[1][0] == pages[2][0]  # every claim, its numbers and its stability
    assert pages[1][1] == pages[2][1]  # every figure, byte for byte
    assert pages[1][2] == pages[2][2]  # the timings table names the same parts
