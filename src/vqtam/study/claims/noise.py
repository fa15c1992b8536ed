"""C3, C4 and C4b (input noise, E3), on the closed loop (headline) with two more readings.

``E3`` is the closed loop with fresh white noise on the whole input vector at every step
(the headline); ``E3_one_step`` the open-loop one-step reading (noisy input built from the
recorded states, no carry-over); ``E3_delay_line`` sensor noise that stays in the delay line
(each measurement gets its noise once and keeps it while it moves down the window). All
three use the same draws for the three methods, and one set of draws rescaled across the
variances (the same seed at every variance).
"""

from __future__ import annotations

import numpy as np

from ._core import Case, ClaimSpec, register
from .common import levels_by_sign, mci, pooled_curve, smallest_spacing_deg, tolerance
from .memory import RELIABLE

#: C3: "just slightly higher than the noise-free case": at most this factor ...
SLIGHTLY_HIGHER = 2.0
#: ... at every variance whose noise *norm* over the six joints (sigma sqrt(6), the RMS length
#: of one state's noise vector) is at most this fraction of the smallest Euclidean distance
#: between two states of an eight (beyond it a noisy input is as near another state as its
#: own: "very high" noise on the scale of the trajectory). Both in the same units: 6-joint
#: Euclidean lengths.
NOISE_SPACING_FRACTION = 0.5
#: Joints of a state (the noise norm of a state is sigma sqrt(N_JOINTS)).
N_JOINTS = 6


def noise_norm_deg(variance_deg2: float, n_joints: int = N_JOINTS) -> float:
    """RMS Euclidean length of white noise N(0, variance) on one state of ``n_joints``, deg."""
    return float(np.sqrt(float(variance_deg2) * n_joints))


def judged_max_variance(spacing_deg: float, n_joints: int = N_JOINTS) -> float:
    """The largest per-joint variance (deg^2) whose noise norm is within C3's judged range."""
    return (NOISE_SPACING_FRACTION * float(spacing_deg)) ** 2 / n_joints


#: E3's readings: table -> words.
READINGS = {
    "E3": "closed loop, fresh noise on the input vector at every step (headline)",
    "E3_one_step": "open-loop one-step, noisy input built from the recorded states",
    "E3_delay_line": "closed loop, sensor noise kept in the delay line",
}

_THRESHOLDS = {
    "SLIGHTLY_HIGHER": SLIGHTLY_HIGHER,
    "NOISE_SPACING_FRACTION": NOISE_SPACING_FRACTION,
}


def _ratios(records, levels, method="VQTAM") -> list[float]:
    curve = pooled_curve(records, "variance_deg2", levels, method=method)
    return [c[0] / max(curve[0][0], 1e-12) for c in curve]


def c3_numbers(tables: dict, settings) -> dict:
    """C3's named numbers (closed loop judged; the other readings reported)."""
    e3 = tables["E3"]
    levels = sorted({r["variance_deg2"] for r in e3})
    curve = pooled_curve(e3, "variance_deg2", levels, method="VQTAM")
    means, cis = [c[0] for c in curve], [c[1] for c in curve]
    grows = means[-1] - means[0] > cis[0] and all(
        means[i] >= means[i - 1] - cis[i - 1] for i in range(1, len(means))
    )
    spacing = smallest_spacing_deg()
    limit = judged_max_variance(spacing)
    judged = [i for i, v in enumerate(levels) if v <= limit]
    ratio = [m / max(means[0], 1e-12) for m in means]
    worst = max((ratio[i] for i in judged), default=float("nan"))
    slight = bool(judged) and worst <= SLIGHTLY_HIGHER
    other = []
    for table in ("E3_one_step", "E3_delay_line"):
        if tables.get(table):
            r = _ratios(tables[table], levels)
            other.append(
                f"{READINGS[table]}: up to {max(r[i] for i in judged):.1f} x within the judged "
                f"range, {r[-1]:.1f} x at {levels[-1]:g} deg^2"
            )
    tol = tolerance(curve, levels, RELIABLE)
    return {
        "variances_deg2": levels,
        "noise_norm_over_spacing": [noise_norm_deg(v) / spacing for v in levels],
        "vqtam_nrmse_deg": means,
        "vqtam_ci95_deg": cis,
        "smallest_spacing_deg": spacing,
        "judged_max_variance_deg2": limit,
        "n_judged_levels": len(judged),
        "worst_ratio_judged": worst,
        "ratio_at_largest": ratio[-1],
        "grows": bool(grows),
        "slightly_higher": bool(slight),
        "tolerance_deg2": tol,
        "_curve": ", ".join(f"{v:g}: {m:.2f}" for v, m in zip(levels, means, strict=True)),
        "_grows": "holds" if grows else "fails",
        "_slight": "holds" if slight else "fails",
        "_tol": "no noise level" if tol < 0 else f"{tol:g} deg^2",
        "_other": "; ".join(other) or "not run",
        "_judged": ", ".join(f"{levels[i]:g}" for i in judged) or "none",
    }


register(
    ClaimSpec(
        id="C3",
        statement="The error increases gradually with the noise variance, even for very high "
        "values of sigma^2; the resulting error is just slightly higher than the noise-free "
        "case.",
        source="section 4, Fig. 4b",
        experiment="E3",
        numbers=c3_numbers,
        cases=(
            Case(
                "not tested",
                "no variance of the grid is at or below the judged range",
                lambda n: n["n_judged_levels"] < 2,
            ),
            Case(
                "reproduced",
                "(a) it grows gradually: the mean NRMSE at the largest variance exceeds the "
                "noise-free one by more than its CI and never falls by more than a CI from one "
                "level to the next; AND (b) slightly: at every variance whose noise norm over "
                "the six joints (sigma sqrt(6)) is at most {NOISE_SPACING_FRACTION:.0%} of the "
                "smallest Euclidean distance between two states ({smallest_spacing_deg:.1f} "
                "deg, i.e. up to {judged_max_variance_deg2:.1f} deg^2 per joint) the NRMSE is "
                "at most {SLIGHTLY_HIGHER:g} x the noise-free one",
                lambda n: n["grows"] and n["slightly_higher"],
            ),
            Case("partly", "(a) only", lambda n: n["grows"]),
        ),
        otherwise="not reproduced",
        measured="VQTAM mean NRMSE (deg) by variance (deg^2) {_curve} (closed loop); within "
        "the judged range (noise norm <= {NOISE_SPACING_FRACTION:.0%} of the state spacing: "
        "{_judged} deg^2) up to {worst_ratio_judged:.1f} x the noise-free error",
        details="(a) {_grows}, (b) {_slight}. At the largest variance of the grid the NRMSE "
        "is {ratio_at_largest:.0f} x the noise-free one (not judged: where the grid stops is "
        "a choice). VQTAM reproduces the whole eight reliably up to {_tol}. The other "
        "readings, same draws: {_other}. The draws are one set of standard-normal vectors, "
        "rescaled to each variance.",
        needs=("E3",),
        protocol="closed loop, crossing taught once",
    ),
    _THRESHOLDS,
)


def c4_numbers(tables: dict, settings, other: str) -> dict:
    """C4's (or C4b's) named numbers: VQTAM against ``other`` on E3's closed loop."""
    from ...baselines import CTH

    e3 = tables["E3"]
    levels = sorted({r["variance_deg2"] for r in e3})
    noisy = [v for v in levels if v > 0]
    cv = pooled_curve(e3, "variance_deg2", levels, method="VQTAM")
    co = pooled_curve(e3, "variance_deg2", levels, method=other)
    tv, to = tolerance(cv, levels, RELIABLE), tolerance(co, levels, RELIABLE)
    per_run: dict[tuple, dict[str, list[float]]] = {}
    for r in e3:
        if r["variance_deg2"] > 0 and r["method"] in ("VQTAM", other):
            per_run.setdefault((r["eight"], r["seed"]), {}).setdefault(r["method"], []).append(
                r["nrmse_setpoints"]
            )
    gm, gh = mci(np.mean(d["VQTAM"]) - np.mean(d[other]) for d in per_run.values() if len(d) == 2)
    readings = {}
    for table in READINGS:
        if tables.get(table):
            rows = levels_by_sign(tables[table], "method", "VQTAM", other, "variance_deg2", noisy)
            readings[table] = rows
    rows = readings["E3"]
    n_better = sum(r["sign"] < 0 for r in rows)
    n_worse = sum(r["sign"] > 0 for r in rows)
    between = {
        (m, v): float(
            np.nanmean(
                [r["between_states"] for r in e3 if r["method"] == m and r["variance_deg2"] == v]
            )
        )
        for m in ("VQTAM", other)
        for v in noisy
    }
    untestable = dict(getattr(CTH, "untestable_claims", {}) or {}) if other == "CTH" else {}
    rule = tables.get("CTH_rule") or []
    n_rule = sum(r["n"] for r in rule)
    agree = sum(r["agree"] for r in rule)
    agree_table = sum(r["agree_table"] for r in rule)
    cid = "C4b" if other == "CTH" else "C4"
    fmt_tol = lambda t: "none" if t < 0 else f"{t:g} deg^2"  # noqa: E731
    signs = c4_signs(
        {
            "vqtam_tolerance_deg2": tv,
            "other_tolerance_deg2": to,
            "grid_mean_lower": gm + gh < 0,
            "grid_mean_higher": gm - gh > 0,
        }
    )
    names = ("the tolerance", "the grid-averaged NRMSE")
    return {
        "other": other,
        "tolerance_deg2": {"VQTAM": tv, other: to},
        "vqtam_tolerance_deg2": tv,
        "other_tolerance_deg2": to,
        "grid_mean_difference_deg": (gm, gh),
        "grid_mean_lower": bool(gm + gh < 0),
        "grid_mean_higher": bool(gm - gh > 0),
        "per_level_difference_deg": [[r["level"], r["diff_deg"], r["ci95_deg"]] for r in rows],
        "levels_vqtam_lower": int(n_better),
        "levels_vqtam_higher": int(n_worse),
        "n_noisy_levels": len(noisy),
        "readings": {
            t: {"lower": sum(r["sign"] < 0 for r in rs), "higher": sum(r["sign"] > 0 for r in rs)}
            for t, rs in readings.items()
        },
        "cth_rule_inputs": n_rule,
        "cth_rule_agree": agree,
        "cth_rule_agree_table": agree_table,
        "_cth_rule": (
            f"our CTH answers as the rule 'nearest recorded state to s(t), its successor, the "
            f"predecessor breaking the tie at the crossing' on {agree} of {n_rule} noisy inputs "
            f"(the look-up table on {agree_table}; cth_rule)"
            if n_rule
            else "the CTH-rule check did not run"
        ),
        "tolerance_sign": signs[0],
        "nrmse_sign": signs[1],
        "not_testable": cid in untestable,
        "_for": " and ".join(w for w, x in zip(names, signs, strict=True) if x > 0) or "nothing",
        "_against": " and ".join(w for w, x in zip(names, signs, strict=True) if x < 0)
        or "nothing",
        "_nr": f"the {other} better on "
        + " and ".join(w for w, x in zip(names, signs, strict=True) if x < 0)
        if min(signs) < 0
        else "no difference either way: equal tolerances, grid-averaged NRMSE not "
        "significantly different",
        "_reason": untestable.get(cid, ""),
        "_tv": fmt_tol(tv),
        "_to": fmt_tol(to),
        "_gm": f"{gm:+.2f} ± {gh:.2f} deg",
        "_levels": "; ".join(
            f"{r['level']:g}: {r['diff_deg']:+.2f} ± {r['ci95_deg']:.2f}" for r in rows
        ),
        "_readings": "; ".join(
            f"{READINGS[t]}: VQTAM significantly lower at {sum(r['sign'] < 0 for r in rs)} of "
            f"{len(rs)} noise levels, higher at {sum(r['sign'] > 0 for r in rs)} of {len(rs)}"
            for t, rs in readings.items()
        ),
        "_between": "; ".join(
            f"{v:g} deg^2: VQTAM {between[('VQTAM', v)]:.0%}, {other} {between[(other, v)]:.0%}"
            for v in noisy
            if v <= max(to, tv, min(noisy))
        ),
    }


def c4_signs(n: dict) -> tuple[int, int]:
    """The two pieces of C4's evidence as signs, +1 for VQTAM, -1 for the other, 0 neither.

    (tolerance: VQTAM's higher / equal / lower; grid-averaged NRMSE: VQTAM's significantly
    lower / neither / significantly higher). Swapping the two methods negates both.
    """
    tv, to = n["vqtam_tolerance_deg2"], n["other_tolerance_deg2"]
    t = (tv > to) - (tv < to)
    g = int(bool(n["grid_mean_lower"])) - int(bool(n["grid_mean_higher"]))
    return int(t), int(g)


#: C4's rule table, symmetric in the two methods: mirrored evidence (both signs negated)
#: gives the mirrored verdict (reproduced <-> not reproduced, partly <-> partly); no evidence
#: either way is "not reproduced" (the claimed difference is not borne out).
_C4_CASES = (
    Case(
        "not testable",
        "the baseline declares the claim not testable (its ``untestable_claims``)",
        lambda n: n["not_testable"],
        says="{_reason}",
    ),
    Case(
        "reproduced",
        "the evidence favours VQTAM and none favours the {other}: of (a) the tolerance (the "
        "largest noise variance up to which every level of the grid reproduces the whole "
        "eight in >= {RELIABLE:.0%} of the runs) and (b) the NRMSE averaged over the noisy "
        "levels (paired, 95 % CI), at least one is better for VQTAM and neither worse",
        lambda n: min(c4_signs(n)) >= 0 and max(c4_signs(n)) > 0,
        says="VQTAM better on {_for}",
    ),
    Case(
        "partly",
        "the evidence is mixed: one of (a), (b) favours VQTAM and the other the {other} "
        "(whichever way round)",
        lambda n: min(c4_signs(n)) < 0 < max(c4_signs(n)),
        says="mixed: VQTAM better on {_for}, the {other} on {_against}",
    ),
)

_C4_DETAILS = (
    "Paired differences VQTAM - {other} of the NRMSE by noise variance (deg^2): {_levels} "
    "deg; VQTAM significantly lower at {levels_vqtam_lower} of {n_noisy_levels} noise levels "
    "and higher at {levels_vqtam_higher} of {n_noisy_levels} (paired t-tests, Holm-corrected "
    "across the levels). By reading: {_readings}. Why: VQTAM's map has many more neurons than "
    "training pairs; the neurons between the states answer blends of neighbouring states "
    "(topology preservation), so a noisy input that wins one yields a setpoint between "
    "states, while the {other} answers a stored state. Setpoints more than 1 deg from every "
    "recorded state: {_between}."
)

register(
    ClaimSpec(
        id="C4",
        statement="VQTAM is more robust to noise than the (predictive) look-up table.",
        source="section 3.1 (last paragraph), Fig. 4b",
        experiment="E3",
        numbers=lambda t, s: c4_numbers(t, s, "LookupTable"),
        cases=_C4_CASES[1:],
        otherwise="not reproduced",
        otherwise_says="{_nr}",
        measured="tolerance VQTAM {_tv}, LookupTable {_to}; grid-averaged NRMSE difference "
        "VQTAM - LookupTable {_gm}; VQTAM significantly worse at {levels_vqtam_higher} of "
        "{n_noisy_levels} noise levels, better at {levels_vqtam_lower} of {n_noisy_levels} "
        "(Holm)",
        details=_C4_DETAILS,
        needs=("E3",),
        protocol="closed loop, crossing taught once",
    )
)
register(
    ClaimSpec(
        id="C4b",
        statement="VQTAM is more tolerant to noise in the inputs than CTH, because topology "
        "preservation makes its errors increase smoothly with the noise variance.",
        source="section 4, difference (iii)",
        experiment="E3",
        numbers=lambda t, s: c4_numbers(t, s, "CTH"),
        cases=_C4_CASES,
        otherwise="not reproduced",
        otherwise_says="{_nr}",
        measured="tolerance VQTAM {_tv}, CTH {_to}; grid-averaged NRMSE difference VQTAM - "
        "CTH {_gm}; tested against our CTH: {_cth_rule}",
        details=_C4_DETAILS + " CTH is our reconstruction from the published mechanisms "
        "(docs/baselines.md), judged by the same rule as C4; measured, {_cth_rule}.",
        needs=("E3",),
        protocol="closed loop, crossing taught once; against our CTH = the nearest-state-"
        "successor rule ({cth_rule_agree} of {cth_rule_inputs} inputs)",
    )
)
