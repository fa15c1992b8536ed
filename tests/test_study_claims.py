"""The claims' rule tables: each rule at its boundaries, on hand-made numbers and records."""

import copy
import dataclasses

import numpy as np
import pytest

from vqtam.study import VERDICTS, StudySettings, evaluate_claims, run_study
from vqtam.study.claims import (
    CHANCE_LEVEL,
    CLAIMS,
    HALF_SHARE,
    RELIABLE,
    Case,
    ClaimSpec,
    failure_mode,
    register,
    spec,
)
from vqtam.study.claims._core import evaluate
from vqtam.study.claims.memory import binomial_above, chance_in_sequence, crossing_decisions
from vqtam.study.claims.noise import judged_max_variance, noise_norm_deg
from vqtam.study.claims.training import WIDTH_CONVENTIONS, c5_case

IDS = ["C1", "C1p", "C2", "C2p", "C3", "C4", "C4b", "C5", "C6a", "C6b", "C7", "C8", "C9"]


@pytest.fixture(scope="module")
def quick():
    return run_study(StudySettings.quick(), n_jobs=2)


def _by_id(result):
    return {c.id: c for c in evaluate_claims(result)}


def _edit(result, table, fn):
    """A copy of ``result`` whose records of ``table`` are passed through ``fn``."""
    new = copy.copy(result)
    new.tables = dict(result.tables)
    new.tables[table] = [fn(dict(r)) for r in result.tables[table]]
    return new


# ------------------------------------------------------------------ the machinery
def test_the_table_of_claims_and_its_order():
    assert [s.id for s in CLAIMS] == IDS
    for s in CLAIMS:
        assert all(c.verdict in VERDICTS for c in s.cases) and s.otherwise in VERDICTS
        assert s.rule_text().endswith(f"{s.otherwise} otherwise.")


def test_a_new_claim_is_a_few_lines_and_can_be_not_tested(tiny_study):
    new = ClaimSpec(
        id="C99",
        statement="s",
        source="x",
        experiment="E99",
        numbers=lambda t, s: {"k": len(t["E2"]), "_txt": "hello"},
        cases=(Case("reproduced", "k >= {LIMIT_99:g}", lambda n: n["k"] >= 1, says="{_txt}"),),
        otherwise="not reproduced",
        measured="k = {k}, {missing_name}",
    )
    c = evaluate(new, tiny_study.tables, tiny_study.settings)
    assert c.verdict == "reproduced" and c.reading == "hello" and "_txt" not in c.numbers
    assert c.measured.endswith(", ?")  # a missing name prints ?
    absent = dataclasses.replace(new, needs=("E99",))
    assert evaluate(absent, tiny_study.tables, tiny_study.settings).verdict == "not tested"
    register(new, {"LIMIT_99": 1.0})
    try:
        assert CLAIMS[-1].id == "C99" and "k >= 1" in CLAIMS[-1].rule_text()
        c10 = dataclasses.replace(new, id="C10")
        register(c10)  # sorted by number, not registration order
        try:
            ids = [s.id for s in CLAIMS]
            assert ids[-2:] == ["C10", "C99"] and ids.index("C10") > ids.index("C9")
        finally:
            CLAIMS.remove(c10)
        assert _by_id(tiny_study)["C99"].verdict == "reproduced"
    finally:
        CLAIMS.remove(new)


def test_bad_verdicts_and_ids_are_refused():
    with pytest.raises(ValueError, match="verdict"):
        Case("maybe", "x", lambda n: True)
    with pytest.raises(ValueError, match="claim_id"):
        spec("C0")
    with pytest.raises(TypeError, match="ClaimSpec"):
        register("C1")


# ------------------------------------------------------------------ C1
def _m1(**kw):
    r = dict(whole_eight=False, lobes_retraced=0, successor=False, visited=1, in_order=0)
    r.update(kw)
    return r


def test_failure_modes_at_their_boundaries():
    # the paper's half: crossing, 1, 2, 3, crossing
    assert failure_mode(_m1(lobes_retraced=1, successor=True, visited=4, in_order=4)) == "half"
    assert failure_mode(_m1()) == "blend, stall"
    assert failure_mode(_m1(visited=2)) == "blend, lobes"
    assert failure_mode(_m1(successor=True, visited=3, in_order=2)) == "other"
    assert failure_mode(_m1(whole_eight=True, lobes_retraced=2, in_sequence=True)) == "whole"
    # every state in order, but a lobe twice: the crossing's route picked at random
    random_lobes = _m1(whole_eight=True, lobes_retraced=2, in_sequence=False)
    assert failure_mode(random_lobes) == "all states, lobes at random"


def _c1_numbers(n1=10, half=0, whole=0, m2=1.0, p0=1 / 16):
    p = binomial_above(whole, n1, p0)
    return {
        "memory2_min_share": m2,
        "memory1_runs": n1,
        "memory1_half_runs": half,
        "memory1_whole_runs": whole,
        "chance_in_sequence": p0,
        "p_above_chance": p,
        "memory1_above_chance": bool(n1 > 0 and p < CHANCE_LEVEL),
        "_main": "a blend at the crossing, then stalling",
    }


@pytest.mark.parametrize(
    ("numbers", "verdict"),
    [
        (_c1_numbers(half=int(HALF_SHARE * 10)), "reproduced"),  # exactly the share
        (_c1_numbers(half=int(HALF_SHARE * 10) - 1), "partly"),  # one run short: a blend
        (_c1_numbers(half=10, m2=RELIABLE), "reproduced"),
        (_c1_numbers(half=10, m2=RELIABLE - 0.01), "partly"),
        (_c1_numbers(half=10, m2=0.49), "not reproduced"),
        (_c1_numbers(n1=10, half=5, whole=4), "not reproduced"),  # 4 of 10 >> 1 in 16
        # one run in 80 in sequence, where a random lobe choice gives 5 in 80: chance
        (_c1_numbers(n1=80, whole=1), "partly"),
        (_c1_numbers(n1=80, whole=9), "partly"),  # p = 0.059 at chance 1/16
        (_c1_numbers(n1=80, whole=10), "not reproduced"),  # p = 0.026
    ],
)
def test_c1_rule_at_its_boundaries(numbers, verdict):
    assert spec("C1").judge(numbers)[0] == verdict


def test_c1_binomial_test_against_chance_at_its_level():
    # 4 crossings in 16 setpoints (two laps from the crossing): chance 1/16
    assert crossing_decisions(16) == 4 and chance_in_sequence(16) == 1 / 16
    assert crossing_decisions(8) == 2 and crossing_decisions(17) == 5
    assert binomial_above(0, 80, 1 / 16) == 1.0
    # the smallest count that is significant at 5 % for 80 runs at chance 1/16 and 1/8
    for p0, k_sig in ((1 / 16, 10), (1 / 8, 16)):
        assert binomial_above(k_sig, 80, p0) < CHANCE_LEVEL <= binomial_above(k_sig - 1, 80, p0)
    # the p-value is P(X >= k): k = 1 of n = 1 at p0 = 0.5 is 0.5
    assert binomial_above(1, 1, 0.5) == pytest.approx(0.5)
    assert "binomial test" in spec("C1").rule_text()


def _set_memory1(result, **fields):
    def fn(r):
        if r["memory"] == 1:
            r.update(fields)
        return r

    return _edit(result, "E2", fn)


def test_c1_synthetic_one_lobe_retrace_is_the_papers_half(tiny_study):
    c = _by_id(
        _set_memory1(
            tiny_study, whole_eight=False, in_order=4, lobes_retraced=1, successor=True, visited=4
        )
    )["C1"]
    assert c.verdict == "reproduced", c.measured
    assert "retraces half" in c.reading and c.numbers["memory1_half_runs"] == 8


def test_c1_synthetic_blend_stall_is_partly_and_says_so(tiny_study):
    c = _by_id(
        _set_memory1(
            tiny_study, whole_eight=False, in_order=0, lobes_retraced=0, successor=False, visited=1
        )
    )["C1"]
    assert c.verdict == "partly"
    assert "blend at the crossing" in c.reading and "not by retracing half" in c.reading
    assert c.numbers["memory1_modes"]["blend, stall"] == 8


def test_c1_is_not_reproduced_when_memory_1_reproduces_the_eight(tiny_study):
    c = _by_id(_set_memory1(tiny_study, whole_eight=True, in_order=7, in_sequence=True))["C1"]
    assert c.verdict == "not reproduced" and "8 of 8" in c.reading and "binomial" in c.reading
    # all states in order but the lobes out of sequence: memory 1 still fails
    c = _by_id(_set_memory1(tiny_study, whole_eight=True, in_order=7, in_sequence=False))["C1"]
    assert c.verdict == "partly" and c.numbers["memory1_all_states_runs"] == 8


# ------------------------------------------------------------------ C2
def test_c2_rule_at_its_boundaries():
    base = {"n_high_memories": 5, "drop_significant": True}
    judge = spec("C2").judge
    assert judge({**base, "spread_over_drop": 0.10})[0] == "reproduced"
    assert judge({**base, "spread_over_drop": 0.1001})[0] == "partly"
    assert judge({**base, "spread_over_drop": 0.50})[0] == "partly"
    assert judge({**base, "spread_over_drop": 0.51})[0] == "not reproduced"
    assert judge({**base, "drop_significant": False, "spread_over_drop": 0})[0] == (
        "not reproduced"
    )
    assert judge({**base, "n_high_memories": 1})[0] == "not tested"


def test_c2_is_not_reproduced_when_the_error_keeps_falling_with_memory(tiny_study):
    def falling(r):
        r["nrmse_setpoints"] = np.deg2rad({1: 10.0, 2: 6.0, 3: 1.0}[r["memory"]])
        return r

    assert _by_id(_edit(tiny_study, "E2", falling))["C2"].verdict == "not reproduced"


# ------------------------------------------------------------------ C3
def test_c3_rule_at_its_boundaries():
    judge = spec("C3").judge
    n = {"n_judged_levels": 3, "grows": True, "slightly_higher": True}
    assert judge(n)[0] == "reproduced"
    assert judge({**n, "slightly_higher": False})[0] == "partly"
    assert judge({**n, "grows": False})[0] == "not reproduced"
    assert judge({**n, "n_judged_levels": 1})[0] == "not tested"


def test_c3_judges_against_the_state_spacing_not_the_grid_end(tiny_study):
    """2 x noise-free within the judged range passes, whatever the levels beyond it do."""
    t = copy.copy(tiny_study)
    t.tables = dict(tiny_study.tables)
    rows = []
    values = {0: 0.5, 10: 0.9, 20: 1.0, 25: 5.0, 900: 20.0}  # 20 deg^2: exactly 2 x
    for r in (r for r in tiny_study.tables["E3"] if r["variance_deg2"] == 0):
        for v, m in values.items():
            rows.append(dict(r, variance_deg2=v, nrmse_setpoints=np.deg2rad(m + 1e-3 * r["seed"])))
    t.tables["E3"] = rows
    c3 = _by_id(t)["C3"]
    # the noise norm over 6 joints, sigma sqrt(6), against half the 6-joint spacing (>= 22 deg):
    # up to about 21 deg^2 per joint, so 25 deg^2 (noise norm 12.2 deg) is outside
    assert 20 < c3.numbers["judged_max_variance_deg2"] < 25
    assert c3.numbers["n_judged_levels"] == 3
    assert c3.verdict == "reproduced", c3.measured

    def too_high(q):
        if q["variance_deg2"] == 20:
            q["nrmse_setpoints"] = np.deg2rad(1.01 + 1e-3 * q["seed"])
        return q

    assert _by_id(_edit(t, "E3", too_high))["C3"].verdict == "partly"


def test_c3_compares_noise_and_spacing_in_the_same_units():
    # a per-joint variance v gives a 6-joint noise norm sqrt(6 v)
    assert noise_norm_deg(100.0) == pytest.approx(np.sqrt(600.0))
    spacing = 22.4
    limit = judged_max_variance(spacing)
    assert noise_norm_deg(limit) == pytest.approx(0.5 * spacing)
    assert limit == pytest.approx((0.5 * spacing) ** 2 / 6)


# ------------------------------------------------------------------ C4 / C4b
MIRROR = {"reproduced": "not reproduced", "not reproduced": "reproduced", "partly": "partly"}


def _c4(tol_sign, nrmse_sign):
    return {
        "vqtam_tolerance_deg2": 25 + tol_sign,
        "other_tolerance_deg2": 25,
        "grid_mean_lower": nrmse_sign > 0,
        "grid_mean_higher": nrmse_sign < 0,
        "not_testable": False,
    }


@pytest.mark.parametrize("cid", ["C4", "C4b"])
def test_c4_rule_at_its_boundaries(cid):
    judge = spec(cid).judge
    assert judge(_c4(0, 0))[0] == "not reproduced"  # no difference either way
    assert judge(_c4(0, +1))[0] == "reproduced"  # lower NRMSE, equal tolerance
    assert judge(_c4(+1, 0))[0] == "reproduced"
    assert judge(_c4(+1, +1))[0] == "reproduced"
    assert judge(_c4(+1, -1))[0] == "partly"  # higher tolerance, higher NRMSE
    assert judge(_c4(-1, +1))[0] == "partly"  # lower tolerance, lower NRMSE (C4b's case)
    assert judge(_c4(-1, 0))[0] == "not reproduced"


@pytest.mark.parametrize("cid", ["C4", "C4b"])
@pytest.mark.parametrize("tol", [-1, 0, 1])
@pytest.mark.parametrize("nr", [-1, 0, 1])
def test_c4_rule_is_symmetric_in_the_two_methods(cid, tol, nr):
    judge = spec(cid).judge
    here, mirrored = judge(_c4(tol, nr))[0], judge(_c4(-tol, -nr))[0]
    if tol == nr == 0:
        assert here == mirrored == "not reproduced"
    else:
        assert mirrored == MIRROR[here], (tol, nr, here, mirrored)


def test_c4b_and_c7_are_not_testable_when_the_cth_baseline_says_so(tiny_study, monkeypatch):
    from vqtam.baselines import CTH

    monkeypatch.setattr(
        CTH,
        "untestable_claims",
        {"C4b": "recall is a look-up", "C7": "list made up"},
        raising=False,
    )
    claims = _by_id(tiny_study)
    assert (
        claims["C4b"].verdict == "not testable" and claims["C4b"].reading == "recall is a look-up"
    )
    assert claims["C7"].verdict == "not testable"
    assert claims["C4"].verdict != "not testable"


def test_c4_follows_the_noise_tolerance(tiny_study):
    def vqtam_tolerant(r):
        if r["variance_deg2"] > 0:
            r["whole_eight"] = r["method"] == "VQTAM"
            r["nrmse_setpoints"] = np.deg2rad(1.0 if r["method"] == "VQTAM" else 9.0 + r["seed"])
        return r

    claims = _by_id(_edit(tiny_study, "E3", vqtam_tolerant))
    assert claims["C4"].verdict == "reproduced" and claims["C4b"].verdict == "reproduced"

    def lookup_tolerant(r):
        if r["variance_deg2"] > 0:
            r["whole_eight"] = r["method"] != "VQTAM"
        return r

    assert _by_id(_edit(tiny_study, "E3", lookup_tolerant))["C4"].verdict == "not reproduced"


# ------------------------------------------------------------------ C5
def test_c5_rule_at_its_boundaries():
    judge = spec("C5").judge
    assert judge({"n_judged": 3, "n_lower": 3, "n_higher": 0})[0] == "reproduced"
    assert judge({"n_judged": 3, "n_lower": 2, "n_higher": 0})[0] == "partly"
    assert judge({"n_judged": 3, "n_lower": 2, "n_higher": 1})[0] == "partly"  # mixed
    assert judge({"n_judged": 3, "n_lower": 1, "n_higher": 2})[0] == "partly"  # its mirror
    assert judge({"n_judged": 3, "n_lower": 0, "n_higher": 3})[0] == "not reproduced"
    assert judge({"n_judged": 3, "n_lower": 0, "n_higher": 0})[0] == "not reproduced"
    assert judge({"n_judged": 0, "n_lower": 0, "n_higher": 0})[0] == "not tested"


@pytest.mark.parametrize("n_judged", [1, 2, 3, 5])
def test_c5_rule_is_symmetric_in_the_two_neighbourhoods(n_judged):
    judge = spec("C5").judge
    for lo in range(n_judged + 1):
        for hi in range(n_judged + 1 - lo):
            here = judge({"n_judged": n_judged, "n_lower": lo, "n_higher": hi})[0]
            there = judge({"n_judged": n_judged, "n_lower": hi, "n_higher": lo})[0]
            assert here == c5_case(lo, hi, n_judged)
            if lo == hi == 0:
                assert here == there == "not reproduced"
            else:
                assert there == MIRROR[here], (lo, hi, here, there)


def test_c5_width_conventions():
    assert WIDTH_CONVENTIONS["matched radius"] == 25.0
    assert WIDTH_CONVENTIONS["half-width"] == 12.5
    # a uniform over +/- 25 has the variance of a Gaussian of width 25 / sqrt(3)
    assert WIDTH_CONVENTIONS["matched variance"] == pytest.approx(25 / np.sqrt(3), abs=0.005)
    assert set(WIDTH_CONVENTIONS.values()) <= {25.0, *StudySettings.default().gaussian_sigma0s}


def test_c5_judges_only_epoch_counts_at_which_a_map_has_learned(tiny_study):
    def gaussian_lower_while_untrained(r):
        untrained = r["epochs"] == 5
        r["whole_eight"] = not untrained
        lower = (r["neighborhood"] == "gaussian") == untrained
        r["nrmse_setpoints"] = np.deg2rad((1.0 if lower else 3.0) + 0.1 * r["seed"])
        return r

    c5 = _by_id(_edit(tiny_study, "E4", gaussian_lower_while_untrained))["C5"]
    assert c5.numbers["judged_epochs"] == [625]
    assert c5.verdict == "reproduced", c5.measured


def test_c5_counts_are_holm_corrected():
    from vqtam.study.stats import holm

    # 0.04 alone is significant, but not as the larger of two tests at family-wise 5 %
    assert holm([0.04]).tolist() == [True]
    assert holm([0.01, 0.04]).tolist() == [True, True]
    assert holm([0.03, 0.04]).tolist() == [False, False]
    assert holm([0.01, 0.5, 0.024]).tolist() == [True, False, True]
    assert holm([0.01, 0.5, 0.026]).tolist() == [True, False, False]


# ------------------------------------------------------------------ C6, C7
def test_c6_fails_when_a_judged_condition_loses_the_eight(tiny_study):
    def lost(r):
        if r["condition"] != "nominal":
            r["whole_eight"] = False
        return r

    claims = _by_id(_edit(tiny_study, "E6_robot", lost))
    payload = next(c for c in claims["C6a"].numbers["checks"] if "payload" in c["condition"])
    assert not payload["passes"]
    judge = spec("C6a").judge
    assert judge({"n_ok": 4, "n_judged": 4})[0] == "reproduced"
    assert judge({"n_ok": 2, "n_judged": 4})[0] == "partly"
    assert judge({"n_ok": 1, "n_judged": 4})[0] == "not reproduced"
    assert judge({"n_ok": 0, "n_judged": 0})[0] == "not tested"


def test_c7_counts_the_classes_declared_parameters(tiny_study, monkeypatch):
    from vqtam.baselines import CTH

    c7 = _by_id(tiny_study)["C7"]
    paper_rule = next(v for k, v in c7.numbers["counts"].items() if k.startswith("paper"))
    assert len(paper_rule["VQTAM"]) == 2 and len(paper_rule["CTH"]) == 4
    # our CTH declares its six a reconstruction (CTH.untestable_claims)
    assert c7.verdict == "not testable" and "which six" in c7.reading
    monkeypatch.setattr(CTH, "untestable_claims", {})
    assert _by_id(tiny_study)["C7"].verdict == "partly"
    # computed from the class: a CTH declaring 8 non-size parameters gives 2 against 8 and 10
    monkeypatch.setattr(CTH, "training_parameters", tuple(f"p{i}" for i in range(6)))
    assert _by_id(tiny_study)["C7"].verdict == "reproduced"  # 2 vs 6 under the paper's rule


def test_verdicts_do_not_depend_on_the_backend_label(tiny_study):
    other = dataclasses.replace(tiny_study, backend="elsewhere")
    assert [c.verdict for c in evaluate_claims(other)] == [
        c.verdict for c in evaluate_claims(tiny_study)
    ]


# ------------------------------------------------------------------ the quick study
@pytest.mark.slow
def test_on_the_quick_settings(quick):
    claims = _by_id(quick)
    assert [c.id for c in evaluate_claims(quick)] == IDS
    for c in claims.values():
        assert c.verdict in VERDICTS and c.rule and c.measured and c.statement and c.source
    assert claims["C2"].verdict == "reproduced", claims["C2"].measured
    c1 = claims["C1"].numbers
    assert c1["memory1_whole_runs"] == 0
    assert min(c1["memory2_whole_share_per_eight"].values()) >= 0.95
    # memory 1 fails by the blend at the crossing, not by retracing half
    assert claims["C1"].verdict == "partly" and c1["memory1_blend_runs"] > c1["memory1_half_runs"]
