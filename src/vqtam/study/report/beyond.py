"""The report's sections beyond the paper's figures: E6-E9, the claims, limits, settings."""

from __future__ import annotations

import numpy as np

from ...report import Section
from ...report.content import counted
from ..experiments import e8_stretch, e9_recovery
from ..runner import budget
from ..runner.protocol import ORDER_TOLERANCE_FRACTION
from . import summary
from .tables import Context, raw_tables, table

__all__ = [
    "claims_section",
    "e6_robustness",
    "e7_costs",
    "e8_stretch_section",
    "e9_recovery_section",
    "limits",
    "settings",
]


def e6_robustness(ctx: Context) -> Section:
    """E6: robustness to parametric changes (robot, tracking noise, training)."""
    result = ctx.result
    figs = ctx.figs
    s = ctx.result.settings
    t = ctx.result.tables
    robot_rows = summary.e6_robot_rows(t)
    settle = []
    for r in t["settle_check"]:
        twin = next(
            (
                x
                for x in t["E6_robot"]
                if x["eight"] == r["eight"]
                and x["seed"] == r["seed"]
                and x["condition"] == r["condition"]
            ),
            None,
        )
        if twin is None:
            continue
        settle.append(
            {
                "eight": r["eight"],
                "condition": r["condition"],
                "nrmse_measured_deg (1 s)": float(np.rad2deg(r["nrmse_measured"])),
                f"nrmse_measured_deg ({s.settle_time:g} s)": float(
                    np.rad2deg(twin["nrmse_measured"])
                ),
                "tracking_deg (1 s)": float(np.rad2deg(r["tracking"])),
                f"tracking_deg ({s.settle_time:g} s)": float(np.rad2deg(twin["tracking"])),
                "same order": r["in_order"] == twin["in_order"],
            }
        )
    return Section(
        "E6 - robustness to parametric changes",
        "**Robot.** Taught on the kinematic PUMA as in every experiment, reproduced on "
        + (
            "`MujocoPuma` (the PUMA 560 in MuJoCo, inverse-dynamics servo on the encoder "
            "readings that knows only the nominal robot)"
            if getattr(s, "plant", "dynamic") == "mujoco"
            else "`DynamicPuma` (the toolbox's rigid-body dynamics at 1 kHz, computed-torque "
            "control that knows only the nominal robot)"
        )
        + f" carrying each change; {counted(s.n_dynamic_seeds, 'seed')} "
        f"per eight, {s.dynamic_steps} setpoints (one lap), {s.settle_time:g} s per setpoint "
        f"with the reference moving for {s.move_fraction:.0%} of it (the plant's default is "
        f"1 s and 70 %; the check table reruns some conditions with it on seed 0 of "
        f"{result.eights[s.figure_eight]}). "
        "Conditions marked stress lie outside the range the C6 rule judges. **Tracking "
        "noise**: teaching and reproduction on the kinematic PUMA at each level (the "
        f"{s.plant_name}'s controller sees its true joint state, so its only tracking error "
        "is the parametric mismatch above). **Training "
        "parameters**: one at a time, the others at the paper's values (T is n_iter).",
        [
            figs["e6_robot"],
            table(
                "e6_robot",
                robot_rows,
                caption=f"{s.plant_name[0].upper()}{s.plant_name[1:]}, pooled over the eights",
            ),
            table(
                "e6_settle_check",
                settle,
                caption=f"Settle time check: 1 s (plant default) against {s.settle_time:g} s",
            ),
            table(
                "e6_tracking",
                summary.e6_tracking_rows(t),
                caption="Tracking noise (kinematic PUMA)",
            ),
            figs["e6_training"],
            table(
                "e6_training",
                summary.e6_training_rows(t),
                caption="Training parameters, pooled over the eights",
            ),
        ],
    )


def e7_costs(ctx: Context) -> Section:
    """E7: what each method costs (time, memory, parameters)."""
    claims = ctx.claims
    s = ctx.result.settings
    t = ctx.result.tables
    c7 = next(c for c in claims if c.id == "C7")
    cost_rows = summary.e7_rows(t)
    counts = c7.numbers["counts"]
    for row in cost_rows:
        for rule, per in counts.items():
            row[f"parameters, {rule}"] = len(per[row["method"]])
    return Section(
        "E7 - what each method costs",
        "Training time of one fit on a taught eight (median over "
        f"{counted(s.cost_seeds, 'seed')} x 4 eights, the trials running in parallel as "
        "configured); time per closed-loop step "
        "spent in the model (median over the runs of the mean over the steps; VQTAM through "
        "its compiled fast path, the baselines through `predict_next`); bytes of the learned "
        "state (the arrays a saved model holds, less its copy of the training data); training "
        "parameters: `n_training_parameters` of each class and the two counting rules of C7. "
        "Times are wall-clock on this machine and vary from run to run.",
        [table("e7_costs", cost_rows, caption="Costs")],
    )


def e8_stretch_section(ctx: Context) -> Section | None:
    """E8: memory against the length of the repeated stretch (when run)."""
    figs = ctx.figs
    s = ctx.result.settings
    t = ctx.result.tables
    if not t.get("E8"):
        return None
    e8s = s.e8
    return Section(
        "E8 - memory against the length of the repeated stretch",
        "The paper's argument for memory 2 (at the crossing the map needs the current "
        "and the last state), generalised: a trajectory that passes a stretch of L "
        "states twice in the same direction, leaving it to a different side each time, "
        "needs memory L + 1. Trajectories built in the PUMA's workspace (analytic IK "
        f"on the eights' branch; planes: {', '.join(e8s.geometries)}; lobes of "
        f"{e8s.lobe_states} states, states {e8s.spacing:g} m apart on the stretch), "
        f"L = {', '.join(str(L) for L in e8s.stretches)}, {counted(e8s.n_seeds, 'seed')} per "
        "plane; taught, trained (VQTAM with the study's settings; the look-up table "
        f"as a reference) with memories 1 .. L + {e8s.extra_memories} and reproduced "
        "in closed loop for two periods. *Order*: every setpoint nearer the state it "
        "should be than any other; *within tolerance*: also within "
        f"{ORDER_TOLERANCE_FRACTION:.0%} of the smallest distance between states. The "
        "smallest memory is the one from which every longer memory tried also works. "
        "Two teaching protocols: the stretch *taught once* (its recordings reused at the "
        "second pass, so memories <= L see identical windows there and fail by "
        "construction; the figure) and *recorded at each pass* (VQTAM only; memories <= L "
        "really tried, C8 judged here); the table gives both.",
        [
            figs["e8_stretch"],
            table(
                "e8_smallest_memory",
                e8_stretch.table_rows(t["E8"]),
                caption="Smallest memory that reproduces, per stretch length",
            ),
        ],
    )


def e9_recovery_section(ctx: Context) -> Section | None:
    """E9: back to the eight from a wrong start (when run)."""
    figs = ctx.figs
    s = ctx.result.settings
    t = ctx.result.tables
    if not t.get("E9"):
        return None
    e9s = s.e9
    return Section(
        "E9 - back to the eight from a wrong start",
        "The closed loop started from the operator's initial history with every row "
        f"moved by {', '.join(f'{d:g}' for d in e9s.perturbations_deg)} deg "
        f"(Euclidean over the joints; {counted(e9s.n_draws, 'random direction')} per seed, the "
        f"same for every method and size), {counted(e9s.n_seeds, 'seed')} per eight, "
        f"{e9s.n_steps} setpoints. *Back on the eight*: eight consecutive setpoints "
        "within the order tolerance of one lap of the recorded eight in its order "
        "(circling one lobe does not count); *at the state it should be*: the lap is "
        "in phase with an undisturbed start. Perturbations up to "
        f"{e9s.rule_max_deg:g} deg are judged (C9).",
        [
            figs["e9_recovery"],
            table(
                "e9_recovery",
                e9_recovery.table_rows(t["E9"]),
                caption="Back on the eight, per method and start perturbation",
            ),
        ],
    )


def claims_section(ctx: Context) -> Section:
    """Every claim with its rule, reading, stability and measured figures."""
    from ..claims.stability import stability_text

    claims = ctx.claims
    claim_items = []
    for c in claims:
        claim_items.append(
            f"### {c.id}: {c.verdict}\n\n"
            f"**The paper** ({c.source}): {c.statement}\n\n"
            f"**Tested by** {c.experiment}"
            + (f", under: {c.protocol}" if c.protocol else "")
            + f". **Rule**: {c.rule}\n\n"
            + (f"**Verdict**: {c.verdict}: {c.reading}\n\n" if c.reading else "")
            + (f"**Stability**: {stability_text(c.stability)}\n\n" if c.stability else "")
            + f"**Measured**: {c.measured}\n\n{c.details}"
        )
    return Section("Claims, rules and verdicts", "", claim_items)


def limits(ctx: Context) -> Section:
    """What was not reproduced, and what could not be tested as the paper did."""
    claims = ctx.claims
    s = ctx.result.settings
    not_rep = [c for c in claims if c.verdict != "reproduced"]
    lines = [f"- **{c.id} ({c.verdict})**: {c.measured}" for c in not_rep]
    return Section(
        "What we did not reproduce, and what we could not test",
        "**Not (fully) reproduced**\n\n" + ("\n".join(lines) or "- none") + "\n\n"
        "**Could not be tested as the paper did**\n\n"
        "- The robot: a simulated PUMA 560 (kinematic with Gaussian tracking noise; "
        + (
            "in MuJoCo, built from the toolbox's parameters, with the published torque limits"
            if ctx.result.settings.plant == "mujoco"
            else "dynamic with the toolbox's parameters"
        )
        + "), not the paper's real arm under QMOTOR/QRTK "
        "and QNX; real perturbations (backlash, sensor noise, the operator's teaching) are "
        "modelled only by "
        "the tracking noise and the parametric changes of E6.\n"
        "- The trajectories: the paper's four eights are not given; ours are a reconstruction "
        "(`vqtam.robot.paths.eights`), with the same structure (9 states, one crossing).\n"
        "- Fig. 4b's noise protocol: the paper says noise was added to the input vector "
        "but not whether in closed loop or open loop, nor its values; the headline adds it "
        "in closed loop, and E3 also reads it open loop (one step) and as sensor noise kept "
        "in the delay line, on a variance axis from 0 to well above the spacing of the "
        "states.\n"
        "- CTH: rebuilt from the mechanisms the publications' abstracts name (competitive "
        "weights find the current state, lateral Hebbian weights and context units its "
        "successor; docs/baselines.md), with our equations, so C4b compares with our CTH, "
        "not necessarily the published one; C7's CTH side is not testable.\n"
        "- Robustness to parametric changes (C6) is claimed in the abstract, but the paper "
        "shows no test of it; ours uses "
        + (
            f"{counted(s.n_dynamic_seeds, 'seed')} per eight on the {s.plant_name}, as every "
            "experiment.\n"
            if s.n_dynamic_seeds == s.n_seeds
            else f"{counted(s.n_dynamic_seeds, 'seed')} per eight on the {s.plant_name} (the "
            f"kinematic experiments: {s.n_seeds}) to keep the study within its time budget.\n"
        )
        + "- Significance: paired t-tests at 5 %; every count of significant levels of a "
        "grid (noise variances, epoch counts) is Holm-corrected across that grid.\n"
        "- The paper gives no statistics; its figures' numbers are not in the text, so only "
        "shapes and orderings can be compared, never values.",
    )


def settings(ctx: Context) -> Section:
    """Settings, software, seeds, timings, the rerun command and the raw tables."""
    result = ctx.result
    s = ctx.result.settings
    timings = ctx.timings
    command = ctx.command
    settings_rows = [{"setting": k, "value": str(v)} for k, v in s.describe().items()]
    version_rows = [{"package": k, "version": v} for k, v in result.versions.items()]
    time_rows = [{"part": k, "seconds": v} for k, v in timings.items()]
    budget_rows = budget.summarize(result.tables.get("budget") or [])
    return Section(
        "Settings, software, seeds and how to rerun",
        f"Rerun this report with\n\n```\n{command}\n```\n\n"
        f"Trials ran as {result.backend}. Seeds 0-{s.n_seeds - 1} per eight ({s.plant_name} "
        f"runs 0-{max(s.n_dynamic_seeds - 1, 0)}, costs timed on 0-{max(s.cost_seeds - 1, 0)}), "
        f"base seed {s.base_seed}; the same command gives the same numbers (times excepted), "
        "serially, with joblib or on a Dask cluster. Per-run records: `tables/runs_*.csv`.",
        [
            table("timings", time_rows, caption="Wall time of this run (seconds)"),
            table(
                "budget",
                budget_rows,
                caption="Where the time went, per experiment (CPU and wall seconds summed "
                "over the trials, which run in parallel, and over the report's own tasks, "
                "its figures and its verdicts' stability; numba's first-call compilation on "
                "its own row)",
            ),
            table("settings", settings_rows, caption="Settings"),
            table("versions", version_rows, caption="Software"),
            *raw_tables(result),
        ],
    )
