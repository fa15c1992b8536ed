"""C5 (neighbourhoods, E4/E5) and C6a/C6b (robustness, E6)."""

from __future__ import annotations

import numpy as np

from ...report.content import counted
from ..stats import paired_differences
from ._core import Case, ClaimSpec, register
from .common import deg, levels_by_sign, mci
from .memory import RELIABLE

# ---------------------------------------------------------------------------------- C5
#: The bubble's radius (the paper's sigma0) and the Gaussian width that each convention of
#: "the same neighbourhood width" gives it: sigma0 = radius (the paper's one sigma0 for both),
#: the bubble's variance (a uniform over +/- r has variance r^2 / 3), the bubble's radius at
#: two Gaussian widths (the Gaussian's half-width; a bubble of radius 2 sigma0).
BUBBLE_RADIUS = 25.0
WIDTH_CONVENTIONS = {
    "matched radius": BUBBLE_RADIUS,
    "matched variance": round(BUBBLE_RADIUS / np.sqrt(3.0), 2),
    "half-width": BUBBLE_RADIUS / 2.0,
}


def c5_case(n_lower: int, n_higher: int, n_judged: int) -> str:
    """C5's rule on the counts of judged epoch counts: symmetric in the two neighbourhoods.

    Swapping bubble and Gaussian (``n_lower`` <-> ``n_higher``) swaps "reproduced" and "not
    reproduced" and keeps "partly"; no significant count at all is "not reproduced".
    """
    if n_judged == 0:
        return "not tested"
    if n_lower == n_judged:
        return "reproduced"
    if n_higher == n_judged or n_lower + n_higher == 0:
        return "not reproduced"
    return "partly"


def _learned(records, ep: int, nbh: str, sigma0: float | None = None) -> float:
    rs = [
        r
        for r in records
        if r["epochs"] == ep
        and r["neighborhood"] == nbh
        and (sigma0 is None or r.get("sigma0") == sigma0)
    ]
    return float(np.mean([r["whole_eight"] for r in rs])) if rs else 0.0


def _c5_pair(bubble: list[dict], gauss: list[dict], epochs, value: str) -> dict:
    """Bubble against one Gaussian: judged epochs (either map learned), Holm signs."""
    recs = bubble + gauss
    common = {r["epochs"] for r in bubble} & {r["epochs"] for r in gauss}
    judged = [
        ep
        for ep in epochs
        if ep in common
        and max(_learned(bubble, ep, "bubble"), _learned(gauss, ep, "gaussian")) >= RELIABLE
    ]
    rows = levels_by_sign(recs, "neighborhood", "bubble", "gaussian", "epochs", judged, value)
    return {
        "judged": judged,
        "rows": rows,
        "lower": [r["level"] for r in rows if r["sign"] < 0],
        "higher": [r["level"] for r in rows if r["sign"] > 0],
    }


def c5_numbers(tables: dict, settings) -> dict:
    """C5's named numbers: closed loop judged; one-step and sigma0 sensitivity reported."""
    e4 = tables["E4"]
    epochs = sorted({r["epochs"] for r in e4})
    bubble = [r for r in e4 if r["neighborhood"] == "bubble"]
    gauss = [r for r in e4 if r["neighborhood"] == "gaussian"]
    head = _c5_pair(bubble, gauss, epochs, "nrmse_setpoints")
    readings = {"closed loop, sigma0 25": head}
    if e4 and "nrmse_one_step" in e4[0]:
        readings["one-step, sigma0 25"] = _c5_pair(bubble, gauss, epochs, "nrmse_one_step")
    other = tables.get("E4_sigma0") or []
    for s0 in sorted({r["sigma0"] for r in other}, reverse=True):
        g = [r for r in other if r["sigma0"] == s0]
        for label, value in (("closed loop", "nrmse_setpoints"), ("one-step", "nrmse_one_step")):
            if g and value in g[0]:
                readings[f"{label}, Gaussian sigma0 {s0:g}"] = _c5_pair(bubble, g, epochs, value)
    conventions = {}
    for name, s0 in WIDTH_CONVENTIONS.items():
        key = (
            "closed loop, sigma0 25"
            if s0 == BUBBLE_RADIUS
            else f"closed loop, Gaussian sigma0 {s0:g}"
        )
        if key in readings:
            v = readings[key]
            conventions[name] = {
                "sigma0": s0,
                "verdict": c5_case(len(v["lower"]), len(v["higher"]), len(v["judged"])),
                "bubble_lower": len(v["lower"]),
                "bubble_higher": len(v["higher"]),
                "judged": len(v["judged"]),
            }
    untrained = [ep for ep in epochs if ep not in head["judged"]]
    lst = lambda xs: ", ".join(map(str, xs)) or "none"  # noqa: E731
    return {
        "epochs": epochs,
        "judged_epochs": head["judged"],
        "n_judged": len(head["judged"]),
        "n_lower": len(head["lower"]),
        "n_higher": len(head["higher"]),
        "per_epochs": [
            {
                "epochs": r["level"],
                "diff_deg": r["diff_deg"],
                "ci95_deg": r["ci95_deg"],
                "p": r["p"],
                "sign_holm": r["sign"],
                "bubble_whole": _learned(bubble, r["level"], "bubble"),
                "gaussian_whole": _learned(gauss, r["level"], "gaussian"),
            }
            for r in head["rows"]
        ],
        "readings": {
            k: {"judged": v["judged"], "bubble_lower": v["lower"], "bubble_higher": v["higher"]}
            for k, v in readings.items()
        },
        "width_conventions": conventions,
        "_conventions": "; ".join(
            f"{k} (Gaussian sigma0 {v['sigma0']:g}): {v['verdict']}"
            for k, v in conventions.items()
        ),
        "_lower": lst(head["lower"]),
        "_higher": lst(head["higher"]),
        "_untrained": lst(untrained),
        "_rows": "; ".join(
            f"{r['level']}: {r['diff_deg']:+.2f} ± {r['ci95_deg']:.2f} (p {r['p']:.2g})"
            for r in head["rows"]
        )
        or "none",
        "_sens": "; ".join(
            f"against the Gaussian at sigma0 {k.rsplit(' ', 1)[1]}: bubble lower at "
            f"{len(v['lower'])} of {len(v['judged'])}, Gaussian lower at {len(v['higher'])}"
            for k, v in readings.items()
            if k.startswith("closed loop, Gaussian")
        )
        or "no other sigma0 run",
        "_readings": "; ".join(
            f"{k}: bubble lower at {len(v['lower'])} of {len(v['judged'])} judged epoch counts, "
            f"Gaussian lower at {len(v['higher'])} of {len(v['judged'])}"
            for k, v in readings.items()
        ),
    }


register(
    ClaimSpec(
        id="C5",
        statement="The rectangular neighbourhood always provided lower values for the error "
        "than the Gaussian one (for every number of training epochs).",
        source="section 4, Fig. 5a",
        experiment="E4, E5",
        numbers=c5_numbers,
        cases=(
            Case(
                "not tested",
                "no epoch count of the grid has a map that has learned (reproduces the whole "
                "eight in >= {RELIABLE:.0%} of the runs)",
                lambda n: c5_case(n["n_lower"], n["n_higher"], n["n_judged"]) == "not tested",
            ),
            Case(
                "reproduced",
                "the bubble is significantly lower (paired t-tests, Holm-corrected across the "
                "judged epoch counts) at every judged epoch count: those at which at least one "
                "of the two maps has learned (reproduces the whole eight in >= {RELIABLE:.0%} "
                "of the runs)",
                lambda n: c5_case(n["n_lower"], n["n_higher"], n["n_judged"]) == "reproduced",
                says="with sigma0 = 25 for both; other widths: {_sens}",
            ),
            Case(
                "not reproduced",
                "the Gaussian is significantly lower at every judged epoch count (the mirror "
                "of the case above), or neither is significantly lower at any",
                lambda n: c5_case(n["n_lower"], n["n_higher"], n["n_judged"]) == "not reproduced",
                says="the bubble lower at {n_lower} of {n_judged} judged epoch counts, the "
                "Gaussian at {n_higher} ({_sens})",
            ),
        ),
        otherwise="partly",
        otherwise_says="the bubble lower at {n_lower} of {n_judged} judged epoch counts, the "
        "Gaussian at {n_higher}: the evidence is partial or mixed, whichever side it favours "
        "({_sens})",
        measured="bubble significantly lower at {n_lower} of {n_judged} judged epoch counts "
        "({_lower}), higher at {n_higher} of {n_judged} ({_higher}); closed loop, Gaussian "
        "sigma0 = bubble radius = 25; not judged (neither map learned): {_untrained}",
        details="Differences bubble - Gaussian (deg) at the judged epoch counts: {_rows}. "
        "Readings and width conventions (Holm within each): {_readings}. The paper gives one "
        "sigma0 for both neighbourhoods; a Gaussian of width sigma0 reaches far less than a "
        "bubble of radius sigma0, so the comparison depends on that convention.",
        needs=("E4",),
        protocol="closed loop, crossing taught once; by the Gaussian's width convention: "
        "{_conventions}",
    ),
    {"RELIABLE": RELIABLE},
)


# ---------------------------------------------------------------------------------- C6
def _robust_check(records, field_name, level, ref_level, threshold_deg):
    recs = [r for r in records if r[field_name] == level]
    share = float(np.mean([r["whole_eight"] for r in recs])) if recs else 0.0
    d = paired_differences(records, field_name, level, ref_level, "nrmse_retrieval")
    m, h = mci(d) if len(d) else (0.0, 0.0)
    return share, m, h, bool(share >= RELIABLE and m <= threshold_deg)


_C6A_FIELDS = (
    "condition",
    "judged",
    "whole_share",
    "retrieval_increase_deg",
    "ci95_deg",
    "passes",
)
_C6B_FIELDS = ("parameter", "value", "paper_value", "judged", *_C6A_FIELDS[2:])

_SHARE_CASES = (
    Case("not tested", "no condition is judged", lambda n: n["n_judged"] == 0),
    Case("reproduced", "every judged condition passes", lambda n: n["n_ok"] == n["n_judged"]),
    Case("partly", "at least half do", lambda n: n["n_ok"] >= n["n_judged"] / 2),
)


def _stress_words(check: tuple, robot: list) -> str:
    """One stress condition in words; a condition whose runs all stopped at their first
    setpoint (a 10 kg payload trips the MuJoCo servo's following-error check) has no
    retrieval to measure: it says so, not "+nan deg"."""
    name, _, share, m, h, _ = check
    if np.isfinite(m):
        return f"{name}: {share:.0%} whole, retrieval {m:+.2f} ± {h:.2f} deg"
    cond = name.split(": ", 1)[-1]
    recs = [r for r in robot if r["condition"] == cond]
    stopped = sum(1 for r in recs if r.get("n_steps", 1) == 0)
    return f"{name}: no step made (stopped at the first setpoint in {stopped} of {len(recs)} runs)"


def c6a_numbers(tables: dict, settings) -> dict:
    """C6a's named numbers: each robot condition and tracking-noise level, paired."""
    thr = float(settings.tracking_std_deg)
    checks = []
    robot = tables.get("E6_robot") or []
    for cond in settings.robot_conditions:
        if any(r["condition"] == cond.name for r in robot):
            share, m, h, ok = _robust_check(robot, "condition", cond.name, "nominal", thr)
            plant = getattr(settings, "plant", "dynamic")  # the plant the runs were on
            checks.append((f"{plant}: {cond.name}", cond.in_rule, share, m, h, ok))
    track = tables.get("E6_tracking") or []
    if track:
        for std in settings.tracking_grid_deg:
            share, m, h, ok = _robust_check(
                track, "tracking_std_deg", std, settings.tracking_std_deg, thr
            )
            judged = std <= settings.tracking_rule_max_deg
            checks.append((f"tracking noise {std:g} deg", judged, share, m, h, ok))
    judged = [c for c in checks if c[1]]
    stress = [c for c in checks if not c[1]]
    meas = [deg(r["nrmse_measured"]) for r in robot if r["condition"] != "nominal"]
    return {
        "checks": [dict(zip(_C6A_FIELDS, c, strict=True)) for c in checks],
        "n_ok": sum(c[5] for c in judged),
        "n_judged": len(judged),
        "threshold_deg": thr,
        "tracking_rule_max_deg": settings.tracking_rule_max_deg,
        "n_dynamic_seeds": settings.n_dynamic_seeds,
        "settle_time": settings.settle_time,
        "_judged": "; ".join(f"{c[0]}: {c[2]:.0%}, {c[3]:+.2f} deg" for c in judged),
        "_stress": "; ".join(_stress_words(c, robot) for c in stress) or "none",
        "_worst": f"{max(meas):.2f}" if meas else "nan",
        "_plant": "MuJoCo" if getattr(settings, "plant", "dynamic") == "mujoco" else "dynamic",
        "_dynamic_seeds": counted(settings.n_dynamic_seeds, "seed"),
    }


register(
    ClaimSpec(
        id="C6a",
        statement="The model is robust to parametric changes (of the robot): the generated "
        "responses stay stable, close to the states of the learned trajectory, although the "
        "robot only moves to a neighbourhood of each target.",
        source="abstract, section 3.1 (no test of it is shown in the paper)",
        experiment="E6 (robot)",
        numbers=c6a_numbers,
        cases=(
            Case(
                "not tested",
                "no condition is judged; a condition passes if the eight is reproduced in >= "
                "{RELIABLE:.0%} of the runs AND the retrieval NRMSE (setpoints against the "
                "recorded states) rises, paired against the nominal robot, by at most "
                "{threshold_deg:g} deg (the plant's own tracking noise); judged: payload up to "
                "2 x the PUMA 560's rated 2.5 kg, link masses ±20 %, uncompensated friction, "
                "tracking noise up to {tracking_rule_max_deg:g} deg",
                lambda n: n["n_judged"] == 0,
            ),
            *_SHARE_CASES[1:],
        ),
        otherwise="not reproduced",
        measured="{n_ok} of {n_judged} judged conditions pass; {_judged}",
        details="Stress tests (reported, not judged): {_stress}. On the {_plant} PUMA the "
        "controller knows only the nominal robot; the joints it reaches are off by the "
        "gravity and friction it does not compensate (largest NRMSE of the measured joints "
        "{_worst} deg), and the map, fed those joints, still answers the learned setpoints. "
        "The {_plant} runs use {_dynamic_seeds} per eight, a settle time of "
        "{settle_time:g} s per setpoint (checked against 1 s in the report) and one lap; the "
        "paper's real-robot perturbations could not be tested.",
        protocol="crossing taught once",
    )
)


def c6b_numbers(tables: dict, settings) -> dict:
    """C6b's named numbers: each training value against the paper's, paired."""
    thr = float(settings.tracking_std_deg)
    rec = tables["E6_training"]
    checks = []
    for name, values in settings.training_grid:
        rs = [r for r in rec if r["parameter"] == name]
        if not rs:
            continue
        ref = rs[0]["paper_value"]
        for v in values:
            share, m, h, ok = _robust_check(rs, "value", v, ref, thr)
            in_rule = next(r["in_rule"] for r in rs if r["value"] == v)
            checks.append((name, v, ref, in_rule, share, m, h, ok))
    judged = [c for c in checks if c[3]]
    fails = [c for c in checks if not c[7]]
    words = lambda cs: ", ".join(  # noqa: E731
        f"{c[0]} = {c[1]:g} ({c[4]:.0%} whole, {c[5]:+.2f} deg)" for c in cs
    )
    f_in, f_out = [c for c in fails if c[3]], [c for c in fails if not c[3]]
    return {
        "checks": [dict(zip(_C6B_FIELDS, c, strict=True)) for c in checks],
        "n_ok": sum(c[7] for c in judged),
        "n_judged": len(judged),
        "factor": settings.training_rule_factor,
        "threshold_deg": thr,
        "_fails": (f"; failing: {words(f_in)}" if f_in else "")
        + (f"; failing outside the judged range: {words(f_out)}" if f_out else ""),
        "_all": "; ".join(
            f"{c[0]} = {c[1]:g}{'' if c[3] else ' (not judged)'}: {c[4]:.0%} whole, "
            f"{c[5]:+.2f} ± {c[6]:.2f} deg"
            for c in checks
        ),
    }


register(
    ClaimSpec(
        id="C6b",
        statement="Robust to parametric changes (abstract), read as changes of the training "
        "settings (eta0, sigma0, and the map size and T the paper fixes): they need no fine "
        "tuning.",
        source="abstract ('parametric changes'), section 4 (parameters estimated by the tests)",
        experiment="E6 (training)",
        numbers=c6b_numbers,
        cases=(
            Case(
                "not tested",
                "no value is judged; one parameter at a time, the others at the paper's "
                "values, values from 1/{factor:g} to {factor:g} x the paper's judged; a value "
                "passes if the eight is reproduced in >= {RELIABLE:.0%} of the runs AND the "
                "retrieval NRMSE rises, paired against the paper's setting, by at most "
                "{threshold_deg:g} deg",
                lambda n: n["n_judged"] == 0,
            ),
            *_SHARE_CASES[1:],
        ),
        otherwise="not reproduced",
        measured="{n_ok} of {n_judged} judged values pass{_fails}",
        details="All values (judged and outside the judged range): {_all}.",
        needs=("E6_training",),
        protocol="crossing taught once",
    )
)
