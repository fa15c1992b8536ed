"""C8 (E8): the memory a trajectory needs is the length of its repeated stretch plus one.

The paper's argument for ``memory >= 2`` (section 4: at the crossing the map needs the current
and the last state), generalised to a stretch of L states passed twice; see
:mod:`vqtam.study.experiments.e8_stretch`. Judged on VQTAM and on the order (every setpoint
nearest the
state it should be); the accuracy criterion and the look-up table are reported beside it.
"""

from __future__ import annotations

from ...report.content import counted
from ..experiments import e8_stretch as e8
from ._core import Case, ClaimSpec, register, spec

_THRESHOLDS = {"E8_PARTLY_SHARE": e8.PARTLY_SHARE}


def _found_text(recs: list, method: str, criterion: str, protocol: str) -> str:
    """Per L, the smallest memories found: the report's E8 table's own column, verbatim."""
    label = {"in_order": "order", "reproduced": "order within tolerance"}[criterion]
    rows = [
        r
        for r in e8.table_rows(recs)
        if r["method"] == method and r["criterion"] == label and r["stretch taught"] == protocol
    ]
    return "; ".join(f"L={r['stretch L (states)']}: {r['smallest memory found']}" for r in rows)


def c8_numbers(tables: dict, settings) -> dict:
    """C8's named numbers from E8's records (VQTAM, order; accuracy and look-up table beside)."""
    recs = tables["E8"]
    protocols = {r.get("protocol", "once") for r in recs}
    judged = "each pass" if "each pass" in protocols else "once"
    order = e8.summarize_e8(recs, "VQTAM", "in_order", judged)
    accurate = e8.summarize_e8(recs, "VQTAM", "reproduced", judged)
    table = e8.summarize_e8(recs, "LookupTable", "in_order", "once")
    once = e8.summarize_e8(recs, "VQTAM", "in_order", "once")
    geometries = sorted({r["geometry"] for r in recs})
    seeds = len({r["seed"] for r in recs})
    return {
        "judged_protocol": judged,
        "_judged": {"once": "taught once", "each pass": "recorded at each pass"}[judged],
        "once_n_as_predicted": once["n_as_predicted"],
        "once_n_cases": once["n_cases"],
        "_once": _found_text(recs, "VQTAM", "in_order", "once"),
        "n_cases": order["n_cases"],
        "n_as_predicted": order["n_as_predicted"],
        "share_as_predicted": order["share_as_predicted"],
        "n_shorter": order["n_shorter"],
        "n_longer": order["n_longer"],
        "stretches": order["stretches"],
        "median_smallest": order["median_smallest"],
        "accurate_n_as_predicted": accurate["n_as_predicted"],
        "accurate_n_longer": accurate["n_longer"],
        "table_n_as_predicted": table["n_as_predicted"],
        "_medians": _found_text(recs, "VQTAM", "in_order", judged),
        "_accurate_medians": _found_text(recs, "VQTAM", "reproduced", judged),
        "_grid": f"{counted(len(geometries), 'plane')} ({', '.join(geometries)}) x "
        f"{counted(seeds, 'seed')} x "
        f"L = {', '.join(str(L) for L in order['stretches'])}",
    }


C8_CASES = (
    Case(
        "reproduced",
        "the smallest memory that reproduces the order is L + 1 in every case",
        lambda n: n["n_cases"] > 0 and n["n_as_predicted"] == n["n_cases"],
    ),
    Case(
        "partly",
        "it is L + 1 in at least {E8_PARTLY_SHARE:.0%} of the cases",
        lambda n: n["n_cases"] > 0 and n["share_as_predicted"] >= e8.PARTLY_SHARE,
    ),
)

register(
    ClaimSpec(
        id="C8",
        statement="To decide which route to follow at the crossing the network needs the "
        "current and the last state, so the minimum memory is 2; generalised: a trajectory "
        "that passes a stretch of L states twice needs memory L + 1.",
        source="section 4 (why the minimum memory is 2), generalised by us",
        experiment="E8",
        numbers=c8_numbers,
        cases=C8_CASES,
        otherwise="not reproduced",
        otherwise_says="with the stretch {_judged}, a shorter memory suffices in "
        "{n_shorter} of {n_cases} cases and a longer one is needed in {n_longer}",
        measured="stretch {_judged}: smallest memory = L + 1 in {n_as_predicted} "
        "of {n_cases} cases "
        "(smallest memory found per L, memory: cases: {_medians}); smaller in {n_shorter}, "
        "larger in {n_longer}",
        details="Cases: {_grid}, VQTAM with the study's settings, closed loop on the kinematic "
        "PUMA for two periods. Judged with the stretch recorded at each pass, so that memories "
        "<= L are really tried (taught once, their windows at the two passes are identical and "
        "they fail by construction: then L + 1 in {once_n_as_predicted} of {once_n_cases}, "
        "found per L: {_once}). With the accuracy criterion as well (every setpoint within the "
        "order tolerance of its recorded state) the smallest memory is L + 1 in "
        "{accurate_n_as_predicted} of {n_cases} cases (smallest memory found per L: "
        "{_accurate_medians}); "
        "the look-up table (stretch taught once) meets the prediction in {table_n_as_predicted} "
        "of {n_cases}.",
        needs=("E8",),
        protocol="trajectories built in the PUMA's workspace, stretch {_judged}",
    ),
    _THRESHOLDS,
)


def verdict(numbers: dict) -> str:
    """E8's rule: the verdict of C8 on these named numbers (:func:`c8_numbers`).

    The rule itself is the table of cases registered as C8 (:data:`C8_CASES`): "reproduced"
    when the smallest memory is L + 1 in every case, "partly" when in at least
    :data:`vqtam.study.experiments.e8_stretch.PARTLY_SHARE` of them, "not reproduced"
    otherwise.
    """
    return spec("C8").judge(numbers)[0]
