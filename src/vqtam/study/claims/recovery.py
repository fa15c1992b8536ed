"""C9 (E9): the closed loop comes back to the eight from a start off it.

The paper (section 3.1): the arm reaches only a neighbourhood of each target, so "the
generated responses should be stable, i.e., close enough to the states of the learned
trajectory". See :mod:`vqtam.study.experiments.e9_recovery`. Judged on VQTAM (winner output) at the
perturbations up to ``rule_max_deg``; its local-linear output and the look-up table beside it.
"""

from __future__ import annotations

from ..experiments import e9_recovery as e9
from ._core import Case, ClaimSpec, register, spec

_THRESHOLDS = {"E9_REPRODUCED_SHARE": e9.REPRODUCED_SHARE, "E9_PARTLY_SHARE": e9.PARTLY_SHARE}


def _per_method(n: dict) -> str:
    parts = []
    for m in n["methods"]:
        row = n[m]
        cells = ", ".join(
            f"{d:g} deg {s:.0%}" + ("" if k is None else f" (max {k} steps)")
            for d, s, k in zip(
                n["perturbations_deg"], row["share_returned"], row["max_steps"], strict=True
            )
        )
        parts.append(f"{m}: {cells}")
    return "; ".join(parts)


def c9_numbers(tables: dict, settings) -> dict:
    """C9's named numbers from E9's records."""
    n = e9.summarize_e9(tables["E9"])
    judged = n["rule_perturbations_deg"]
    shares = [
        s
        for d, s in zip(n["perturbations_deg"], n["VQTAM"]["share_returned"], strict=True)
        if d in judged
    ]
    out = {
        "methods": n["methods"],
        "perturbations_deg": n["perturbations_deg"],
        "rule_perturbations_deg": judged,
        "rule_max_deg": max(judged) if judged else float("nan"),
        "vqtam_min_share_judged": min(shares) if shares else float("nan"),
        "n_runs_per_level": n["VQTAM"]["n_runs"][0] if n["VQTAM"]["n_runs"] else 0,
        "_per_method": _per_method(n),
    }
    for m in n["methods"]:
        key = m.replace(" ", "_")
        out[f"{key}_share_returned"] = n[m]["share_returned"]
        out[f"{key}_share_phase_kept"] = n[m]["share_phase_kept"]
        out[f"{key}_max_steps"] = n[m]["max_steps"]
    return out


C9_CASES = (
    Case(
        "reproduced",
        "VQTAM is back on the eight (a whole lap in order) in at least "
        "{E9_REPRODUCED_SHARE:.0%} of the runs at every start perturbation up to "
        "{rule_max_deg:g} deg",
        lambda n: (
            bool(n["rule_perturbations_deg"])
            and n["vqtam_min_share_judged"] >= e9.REPRODUCED_SHARE
        ),
    ),
    Case(
        "partly",
        "in at least {E9_PARTLY_SHARE:.0%} at each",
        lambda n: (
            bool(n["rule_perturbations_deg"]) and n["vqtam_min_share_judged"] >= e9.PARTLY_SHARE
        ),
    ),
)

register(
    ClaimSpec(
        id="C9",
        statement="Since the robot very often moves only to a neighbourhood of the target, the "
        "generated responses should be stable, i.e. close enough to the states of the learned "
        "trajectory.",
        source="section 3.1",
        experiment="E9",
        numbers=c9_numbers,
        cases=C9_CASES,
        otherwise="not reproduced",
        measured="VQTAM back on the eight in {vqtam_min_share_judged:.0%} of the runs at the "
        "worst judged perturbation (judged: up to {rule_max_deg:g} deg)",
        details="Runs back on the eight by start perturbation per history row ({n_runs_per_level} "
        "runs per level; in brackets the most setpoints it took): {_per_method}.",
        needs=("E9",),
        protocol="closed loop on the kinematic PUMA, crossing taught once",
    ),
    _THRESHOLDS,
)


def verdict(numbers: dict) -> str:
    """E9's rule: the verdict of C9 on these named numbers (:func:`c9_numbers`).

    The rule is the table of cases registered as C9 (:data:`C9_CASES`): "reproduced" when
    VQTAM is back on the eight in at least
    :data:`vqtam.study.experiments.e9_recovery.REPRODUCED_SHARE` of the runs at every
    perturbation up to ``rule_max_deg``, "partly" when in at least
    :data:`vqtam.study.experiments.e9_recovery.PARTLY_SHARE` at each, "not reproduced"
    otherwise.
    """
    return spec("C9").judge(numbers)[0]
