"""vqtam.study.experiments.e9_recovery: back to the eight from a wrong start."""

import numpy as np
import pytest

from vqtam.study import e9_recovery as e9
from vqtam.study.claims.recovery import verdict
from vqtam.study.report.figures_beyond import e9_figure


def _cycle():
    # 8 states of one lap, rows 0 and 4 the crossing, far apart (1 rad) from one another
    c = np.zeros((8, 6))
    for j in (1, 2, 3, 5, 6, 7):
        c[j, j % 6] = 1.0 if j < 4 else -1.0
    return c


def _lap(start_state, n):
    return _cycle()[(start_state + np.arange(n)) % 8]


# ---------------------------------------------------------------------------- perturbations
@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("delta", [0.0, 2.0, 20.0])
def test_each_row_moves_by_delta(seed, delta):
    rng = np.random.default_rng(seed)
    h = rng.normal(size=(3, 6))
    out = e9.perturbed_history(h, rng.normal(size=(3, 6)), delta)
    np.testing.assert_allclose(np.rad2deg(np.linalg.norm(out - h, axis=1)), delta, atol=1e-9)


# ---------------------------------------------------------------------------- return step
def test_an_undisturbed_lap_is_back_at_once():
    assert e9.return_step(_lap(1, 16), _cycle(), 0.1) == (0, True, 1)


def test_steps_before_the_lap_are_counted():
    junk = np.full((3, 6), 5.0)
    k, stays, phase = e9.return_step(np.vstack([junk, _lap(6, 12)]), _cycle(), 0.1)
    assert (k, stays, phase) == (3, True, 6)


def test_circling_one_lobe_is_not_back():
    one_lobe = _cycle()[np.array([1, 2, 3, 0] * 5)]
    assert e9.return_step(one_lobe, _cycle(), 0.1) == (None, False, None)


def test_leaving_after_a_lap_does_not_stay():
    path = np.vstack([_lap(1, 9), np.full((2, 6), 5.0)])
    assert e9.return_step(path, _cycle(), 0.1)[:2] == (0, False)


def test_too_short_a_run_cannot_return():
    assert e9.return_step(_lap(1, 7), _cycle(), 0.1) == (None, False, None)


def test_tolerance_boundary():
    tol = 0.1
    inside, outside = _lap(1, 8), _lap(1, 8)
    inside[4, 0] += 0.99 * tol
    outside[4, 0] += 1.01 * tol
    assert e9.return_step(inside, _cycle(), tol)[0] == 0
    assert e9.return_step(outside, _cycle(), tol)[0] is None


# ---------------------------------------------------------------------------- verdict
def _numbers(min_share, judged=(2.0, 10.0)):
    return {"rule_perturbations_deg": list(judged), "vqtam_min_share_judged": min_share}


@pytest.mark.parametrize(
    ("min_share", "expected"),
    [
        (1.0, "reproduced"),
        (0.9, "reproduced"),  # exactly the reproduced share
        (0.89, "partly"),
        (0.5, "partly"),
        (0.49, "not reproduced"),
    ],
)
def test_verdict_boundaries(min_share, expected):
    assert verdict(_numbers(min_share)) == expected


def test_verdict_without_judged_perturbations():
    assert verdict(_numbers(float("nan"), judged=())) == "not reproduced"


def test_summary_of_synthetic_records():
    def rec(delta, returned, steps, stays=True, kept=True):
        return {
            "method": "VQTAM",
            "perturbation_deg": delta,
            "in_rule": delta <= 10,
            "returned": returned,
            "steps_to_return": steps if returned else None,
            "stays": stays,
            "phase_kept": kept and returned,
        }

    recs = [rec(2.0, True, 0), rec(2.0, True, 4, kept=False), rec(20.0, False, None)]
    n = e9.summarize_e9(recs)
    assert n["perturbations_deg"] == [2.0, 20.0] and n["rule_perturbations_deg"] == [2.0]
    row = n["VQTAM"]
    assert row["share_returned"] == [1.0, 0.0]
    assert row["share_phase_kept"] == [0.5, 0.0]
    assert row["median_steps"] == [2.0, None] and row["max_steps"] == [4, None]
    # the claim judges only the perturbations in the rule: 20 deg (never back) is reported
    from vqtam.study.claims import spec
    from vqtam.study.claims._core import evaluate

    c = evaluate(spec("C9"), {"E9": recs}, None)
    assert c.verdict == "reproduced" and c.numbers["vqtam_min_share_judged"] == 1.0
    assert "20 deg 0%" in c.details
    failing = [dict(r, returned=False) if r["steps_to_return"] == 4 else r for r in recs]
    c = evaluate(spec("C9"), {"E9": failing}, None)
    assert c.verdict == "partly" and c.numbers["vqtam_min_share_judged"] == 0.5
    assert evaluate(spec("C9"), {"E9": []}, None).verdict == "not tested"


def test_settings_are_checked():
    with pytest.raises(ValueError, match="n_steps must be an integer >= 8"):
        e9.E9Settings(n_steps=4).check()
    with pytest.raises(ValueError, match="perturbations_deg must be"):
        e9.E9Settings(perturbations_deg=(-1.0,)).check()


# ---------------------------------------------------------------------------- behaviour
@pytest.mark.parametrize("eight_index", range(4))
def test_small_perturbations_come_back_on_every_eight(eight_index):
    from vqtam.study.settings import PAPER_MODEL

    recs = e9.run_case(e9.E9Settings.tiny(), eight_index, 0, tuple(PAPER_MODEL.items()))
    assert {r["method"] for r in recs} == set(e9.E9_METHODS)
    assert len(recs) == len(e9.E9_METHODS) * 2  # two sizes, one draw
    small = [r for r in recs if r["perturbation_deg"] == 2.0]
    assert all(r["completed"] and r["returned"] and r["phase_kept"] for r in small)
    assert all(r["steps_to_return"] == 0 for r in small)
    assert {r["in_rule"] for r in recs} == {True, False}


def test_run_matches_its_tasks_and_the_figure_draws(tmp_path):
    from vqtam.study.settings import PAPER_MODEL

    s = e9.E9Settings.tiny()
    recs = e9.run_e9(s)
    tasks = e9.tasks(s, tuple(PAPER_MODEL.items()))
    assert len(tasks) == 4
    assert tasks[1]() == [r for r in recs if r["eight"] == recs[len(recs) // 4]["eight"]]
    fig = e9_figure(recs, s.rule_max_deg)
    assert len(fig.axes) == 2
    fig.savefig(tmp_path / "e9.png")
    assert (tmp_path / "e9.png").stat().st_size > 1000
