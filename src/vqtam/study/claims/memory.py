"""C1 and C2 (memory order, E1/E2), under both teaching protocols of the crossing.

``E2`` holds the runs with the crossing taught once (one recorded state reused at both
passes), ``E2_each_pass`` the runs with the crossing recorded at each pass (two independent
noisy recordings); see :mod:`vqtam.study.runner.protocol`.
"""

from __future__ import annotations

import numpy as np

from ..stats import mean_ci, noise_ratio_cells, paired_differences
from ._core import Case, ClaimSpec, register
from .common import deg, fmt, mci, share_range

#: Share of runs in which a setting must reproduce the eight to do so "reliably".
RELIABLE = 0.95
#: C1: memory 1 fails "by retracing half" when at least this share of its runs retrace one
#: whole lobe (crossing, 1, 2, 3, crossing or crossing, 5, 6, 7, crossing) and no more.
HALF_SHARE = 0.5
#: C1: memory 1 "reproduces the eight" only when its runs in sequence are significantly more
#: than a random choice of lobe at each crossing would give (one-sided binomial test, this level).
CHANCE_LEVEL = 0.05
#: C2: the spread of the NRMSE over memories >= 2, as a fraction of the drop from 1 to 2.
FLAT_SPREAD = 0.10
FLAT_SPREAD_PARTLY = 0.50

#: Table and wording of each teaching protocol of the crossing.
PROTOCOLS = {
    "E2": "crossing taught once (one recorded state reused at both passes)",
    "E2_each_pass": "crossing recorded at each pass (two independent noisy recordings)",
}

_THRESHOLDS = {
    "RELIABLE": RELIABLE,
    "HALF_SHARE": HALF_SHARE,
    "CHANCE_LEVEL": CHANCE_LEVEL,
    "FLAT_SPREAD": FLAT_SPREAD,
    "FLAT_SPREAD_PARTLY": FLAT_SPREAD_PARTLY,
}


def failure_mode(r: dict) -> str:
    """How one memory-1 run ends, from its counts (mutually exclusive, in this order).

    ``"whole"``: all 7 states in order and every setpoint in the eight's sequence; ``"all
    states, lobes at random"``: all 7 states in order, but the lobes not in the eight's
    sequence (e.g. the same lobe twice); ``"half"``: one whole lobe retraced (the paper's
    Fig. 3b); ``"blend, stall"``: neither successor of the crossing reached and no other state
    visited (the crossing's neuron answers the blend of its two successors); ``"blend,
    lobes"``: neither successor reached, but states of the lobes visited out of order;
    ``"other"``: anything else.
    """
    if r["whole_eight"]:
        return "whole" if r.get("in_sequence", True) else "all states, lobes at random"
    if r.get("lobes_retraced", 0) >= 1:
        return "half"
    if not r["successor"]:
        return "blend, stall" if r["visited"] <= 1 else "blend, lobes"
    return "other"


MODES = ("whole", "all states, lobes at random", "half", "blend, stall", "blend, lobes", "other")


def crossing_decisions(n_steps: int, lobe: int = 4) -> int:
    """Setpoints of a closed-loop run that leave the crossing: a lobe must be chosen there.

    The run starts at the crossing (state 0) and setpoint j calls for state j + 1, so the
    setpoints j = 0, 4, 8, ... (the crossing's successors 1 and 5) are the choices: 4 in the
    study's 16 setpoints (two laps), so a random lobe choice is in sequence with chance 1/16.
    """
    return len(range(0, int(n_steps), int(lobe)))


def chance_in_sequence(n_steps: int) -> float:
    """Chance that a run picking a lobe at random (1/2) at each crossing is in sequence."""
    return 0.5 ** crossing_decisions(n_steps)


def binomial_above(k: int, n: int, p0: float) -> float:
    """One-sided binomial p-value P(X >= k) for X ~ Binomial(n, p0) (1.0 when n = 0)."""
    if n <= 0 or k <= 0:
        return 1.0
    from scipy.stats import binom

    return float(binom.sf(k - 1, n, p0))


def c1_numbers(tables: dict, settings, table: str = "E2") -> dict:
    """C1's named numbers from one protocol's E2 table."""
    e2 = tables[table]
    m1 = [r for r in e2 if r["memory"] == 1]
    m2 = [r for r in e2 if r["memory"] == 2]
    eights = list(dict.fromkeys(r["eight"] for r in e2))
    m2_share = {
        e: float(np.mean([r["whole_eight"] for r in m2 if r["eight"] == e])) for e in eights
    }
    modes = {k: 0 for k in MODES}
    per: dict[str, dict[str, int]] = {e: {k: 0 for k in MODES} for e in eights}
    for r in m1:
        k = failure_mode(r)
        modes[k] += 1
        per[r["eight"]][k] += 1
    n1 = len(m1)
    blend = modes["blend, stall"] + modes["blend, lobes"]
    fails = [(k, v) for k, v in modes.items() if k != "whole" and v]
    how = ", ".join(f"{_MODE_WORDS[k]} in {v}" for k, v in fails) or "none"
    main = max(fails, key=lambda kv: kv[1])[0] if fails else "whole"
    others = max((v for k, v in fails if not k.startswith("blend")), default=0)
    n_steps = int(getattr(settings, "n_steps", 16))
    p0 = chance_in_sequence(n_steps)
    p_above = binomial_above(modes["whole"], n1, p0)
    main_words = (
        f"a blend at the crossing ({blend} of {n1} runs: stalling in {modes['blend, stall']}, "
        f"lobe states out of order in {modes['blend, lobes']})"
        if blend and blend >= others
        else _MODE_WORDS[main]
    )
    ratio = (
        _ratio_numbers(tables.get("E1_ratio") or []) if table == "E2_each_pass" else {"_ratio": ""}
    )
    return {
        **ratio,
        "protocol": PROTOCOLS[table],
        "memory2_whole_share_per_eight": m2_share,
        "memory2_min_share": min(m2_share.values()) if m2_share else 0.0,
        "memory1_runs": n1,
        "memory1_whole_runs": modes["whole"],
        "crossing_decisions": crossing_decisions(n_steps),
        "chance_in_sequence": p0,
        "chance_runs": p0 * n1,
        "p_above_chance": p_above,
        "memory1_above_chance": bool(n1 > 0 and p_above < CHANCE_LEVEL),
        "memory1_all_states_runs": modes["whole"] + modes["all states, lobes at random"],
        "memory1_half_runs": modes["half"],
        "memory1_blend_runs": blend,
        "memory1_modes": modes,
        "memory1_modes_per_eight": per,
        "memory1_max_in_order": int(max((r["in_order"] for r in m1), default=0)),
        "memory1_nrmse_deg": mci(r["nrmse_setpoints"] for r in m1),
        "memory2_nrmse_deg": mci(r["nrmse_setpoints"] for r in m2),
        "_m2_range": share_range(m2_share) if m2_share else "none",
        "_how": how,
        "_main": main_words,
        "_nr1": fmt(*mci(r["nrmse_setpoints"] for r in m1)),
        "_nr2": fmt(*mci(r["nrmse_setpoints"] for r in m2)),
    }


def _ratio_numbers(records: list) -> dict:
    """C1p against the teaching / tracking noise ratio (E1r), and the headline's argument."""
    if not records:
        return {"_ratio": "the noise-ratio grid (E1r) did not run"}
    cs = noise_ratio_cells(records)
    word = lambda c: (  # noqa: E731
        f"{c['teaching_std_deg']:g}/{c['tracking_std_deg']:g} deg: {c['in_sequence']} of "
        f"{c['runs']}"
    )
    low = min(cs, key=lambda c: c["ratio"])
    high = max(cs, key=lambda c: c["ratio"])
    diag = [c for c in cs if c["ratio"] == 1.0]
    return {
        "ratio_cells": cs,
        "_ratio": "Against the noise ratio (E1r: memory 1, crossing recorded at each pass, "
        "teaching / tracking noise per joint): "
        + "; ".join(word(c) for c in cs)
        + f". The outcome follows the ratio, not the size: from {word(low)} (ratio "
        f"{low['ratio']:g}) to {word(high)} (ratio {high['ratio']:g}); at ratio 1 "
        + ", ".join(word(c) for c in diag)
        + ". So no noise size makes either protocol the paper's; the headline C1 takes the "
        "crossing taught once because the paper's own explanation of Fig. 3b (the map must "
        "see the crossing as one state, and only the last state tells the route) needs the "
        "two passes to be one state, i.e. the ratio's limit 0, where the grid's smallest ratio "
        "points.",
    }


_MODE_WORDS = {
    "whole": "the whole eight",
    "all states, lobes at random": "all states, but the lobes out of the eight's sequence",
    "half": "one lobe retraced (the paper's half)",
    "blend, stall": "a blend at the crossing, then stalling",
    "blend, lobes": "a blend at the crossing, then lobes out of order",
    "other": "a successor reached, no whole lobe",
}


def _c1(table: str, cid: str) -> ClaimSpec:
    return ClaimSpec(
        id=cid,
        statement="With memory 1 the robot is unable to retrieve the whole trajectory, only "
        "half of it; memory 2 reproduces it in the correct temporal order.",
        source="section 4, Fig. 3",
        experiment="E1" if table == "E2" else "E1 (crossing recorded at each pass)",
        numbers=lambda t, s: c1_numbers(t, s, table),
        cases=(
            Case(
                "not reproduced",
                "memory 2 reproduces the whole eight in fewer than 50 % of the runs on some "
                "eight, or memory 1 reproduces it (every setpoint in the eight's sequence) in "
                "significantly more runs than a random choice of lobe at each of the "
                "{crossing_decisions} crossings of a run would (chance {chance_in_sequence:.3g}, "
                "{chance_runs:.1f} of {memory1_runs} runs; one-sided binomial test at "
                "{CHANCE_LEVEL:.0%})",
                lambda n: n["memory2_min_share"] < 0.5 or n["memory1_above_chance"],
                says="memory 1 reproduces the whole eight in sequence in {memory1_whole_runs} "
                "of {memory1_runs} runs (chance {chance_runs:.1f}, binomial p "
                "{p_above_chance:.2g})",
            ),
            Case(
                "reproduced",
                "memory 2 reproduces the whole eight in >= {RELIABLE:.0%} of the runs on every "
                "eight AND memory 1 retraces exactly one lobe (crossing, 1, 2, 3, crossing: the "
                "paper's half) in >= {HALF_SHARE:.0%} of its runs",
                lambda n: (
                    n["memory2_min_share"] >= RELIABLE
                    and n["memory1_half_runs"] >= HALF_SHARE * n["memory1_runs"]
                ),
                says="memory 1 retraces half of the eight (one lobe) in {memory1_half_runs} of "
                "{memory1_runs} runs",
            ),
        ),
        otherwise="partly",
        otherwise_says="memory 1 fails (in sequence in {memory1_whole_runs} of "
        "{memory1_runs} runs, not above chance), but by {_main}, not by retracing half "
        "({memory1_half_runs} of {memory1_runs} runs retrace one lobe)",
        measured="memory 2: whole eight in {_m2_range} of the runs on each eight, NRMSE "
        "{_nr2}; memory 1: all 7 states in order in {memory1_all_states_runs} of "
        "{memory1_runs} runs, the whole eight in sequence in {memory1_whole_runs}; how it "
        "fails: {_how}; NRMSE {_nr1}",
        details="A run's failure is classified from its counts: one lobe retraced = the "
        "crossing, the three states of one lobe and the crossing again in order (the paper's "
        "half, Fig. 3b); a blend = neither successor of the crossing (state 1 or 5) ever "
        "reached: the neuron that wins at the crossing is trained towards both successors and "
        "answers their blend; after it the run stalls near the crossing or visits lobe states "
        "out of order. At most {memory1_max_in_order} of 7 states in order. {_ratio}",
        needs=(table,),
        protocol="{protocol}",
    )


def c2_numbers(tables: dict, settings, table: str = "E2") -> dict:
    """C2's named numbers from one protocol's E2 table."""
    e2 = tables[table]
    mems = sorted({r["memory"] for r in e2})
    means = {m: mci(r["nrmse_setpoints"] for r in e2 if r["memory"] == m) for m in mems}
    high = [m for m in mems if m >= 2]
    dm, dh, _ = mean_ci(paired_differences(e2, "memory", 1, 2, "nrmse_setpoints"))
    drop, drop_h = deg(dm), deg(dh)
    hm = [means[m][0] for m in high]
    spread = max(hm) - min(hm) if hm else float("nan")
    return {
        "protocol": PROTOCOLS[table],
        "n_high_memories": len(high),
        "nrmse_by_memory_deg": {str(m): means[m] for m in mems},
        "drop_deg": (drop, drop_h),
        "drop_significant": bool(drop - drop_h > 0),
        "spread_deg": spread,
        "spread_over_drop": spread / drop if drop > 0 else float("inf"),
        "_curve": ", ".join(f"{m}: {means[m][0]:.2f}" for m in mems),
        "_drop": fmt(drop, drop_h),
        "_high": f"{high[0]}-{high[-1]}" if high else "none",
    }


def _c2(table: str, cid: str) -> ClaimSpec:
    return ClaimSpec(
        id=cid,
        statement="NRMSE is very high for memory 1 and from memory 2 on remains practically "
        "the same.",
        source="section 4, Fig. 4a",
        experiment="E2" if table == "E2" else "E2 (crossing recorded at each pass)",
        numbers=lambda t, s: c2_numbers(t, s, table),
        cases=(
            Case(
                "not tested",
                "fewer than two memories >= 2 were run",
                lambda n: n["n_high_memories"] < 2,
            ),
            Case(
                "reproduced",
                "memory 1's NRMSE is significantly above memory 2's (paired 95 % CI) AND the "
                "spread (max - min) of the mean NRMSE over memories >= 2 is at most "
                "{FLAT_SPREAD:.0%} of the drop from memory 1 to 2",
                lambda n: n["drop_significant"] and n["spread_over_drop"] <= FLAT_SPREAD,
            ),
            Case(
                "partly",
                "the drop is significant and the spread at most {FLAT_SPREAD_PARTLY:.0%} of it",
                lambda n: n["drop_significant"] and n["spread_over_drop"] <= FLAT_SPREAD_PARTLY,
            ),
        ),
        otherwise="not reproduced",
        otherwise_says="memory 1's error is not far above memory 2's",
        measured="mean NRMSE (deg) by memory {_curve}; drop 1->2 {_drop}, spread over "
        "memories {_high} {spread_deg:.3f} deg = {spread_over_drop:.1%} of the drop",
        details="Memories 2 to 6 reproduce the eight equally well: every delay window of the "
        "closed eight is already unique with memory 2, so a longer window adds dimensions to "
        "x_in but no information; the remaining error is the teaching noise the map learned.",
        needs=(table,),
        protocol="{protocol}",
    )


for _table, _suffix in (("E2", ""), ("E2_each_pass", "p")):
    register(_c1(_table, f"C1{_suffix}"), _THRESHOLDS)
for _table, _suffix in (("E2", ""), ("E2_each_pass", "p")):
    register(_c2(_table, f"C2{_suffix}"), _THRESHOLDS)
