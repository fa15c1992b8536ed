"""The report's sections on the paper's own experiments: headline, protocol, E1-E5 (Figs. 3-5)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...report import Section
from ...report.content import counted
from ..claims import RELIABLE
from ..runner.protocol import ORDER_TOLERANCE_FRACTION, order_tolerance
from ..stats import noise_ratio_cells
from . import summary
from .tables import Context, bubble_minus_gaussian, headline_rows, pooled, table

__all__ = [
    "e1_reproduction",
    "e2_memory",
    "e3_noise",
    "e4_epochs",
    "e5_base_joint",
    "headline",
    "protocol",
    "protocol_text",
]


def protocol_text(result: Any) -> str:
    """The protocol every run follows (Markdown)."""
    s = result.settings
    from ...robot import figure_eights

    tols = [np.rad2deg(order_tolerance(e)) for e in figure_eights()]
    p = s.model_params
    return f"""
All experiments run on the embedded simulated PUMA 560 (roboticstoolbox-python's `Puma560`) and
the four reconstructed figure-eights of `vqtam.robot.figure_eights()` (9 states each; states 0,
4 and 8 are the crossing, 1-3 and 5-7 the two lobes). One *run* is one eight and one seed.

- **Teaching** (the paper's walk-through):
  `teach(KinematicPuma(tracking_std_deg={s.tracking_std_deg:g}, random_state=seed), eight.joints)`;
  the *recorded* states, tracking error included, are the training trajectory.
- **Training**: `TrajectoryModel` on the recorded eight as a closed sequence (8 training
  pairs), the paper's settings unless an experiment varies one: memory {p["memory"]},
  {p["n_neurons"]} neurons on a chain, {p["neighborhood"]} neighbourhood, eta0 {p["eta0"]:g},
  sigma0 {p["sigma0"]:g}, T = {p["n_iter"]} iterations, both decaying linearly to 0.
- **Reproduction** in closed loop (`vqtam.robot.reproduce`, the paper's Fig. 2) from the
  operator's initial state (the window ending at the crossing), {s.n_steps} setpoints (two
  laps) on a `KinematicPuma` with the same tracking noise: the model predicts the setpoint, the
  plant reaches it up to N(0, ({s.tracking_std_deg:g} deg)^2) per joint, the measured joints are
  fed back.
- **NRMSE** (eq. 14, `vqtam.nrmse`, radians inside, degrees here) between the states the eight
  calls for (states 1, 2, ..., 8, 1, ...) and **the setpoints the model retrieved** (the
  paper's theta-hat; the headline measure). Also reported: the NRMSE of the **measured joints**
  (what the arm did), and the **retrieval** NRMSE (setpoints against the recorded states the
  model learned, which removes the teaching noise).
- **Reproduced in order**: a state counts when a setpoint comes within {ORDER_TOLERANCE_FRACTION:g}
  of the smallest distance between two states of the eight ({min(tols):.1f}-{max(tols):.1f} deg
  on our eights) of the recorded state, right after one near its predecessor on the eight; *the
  whole eight* = all 7 distinct states so reached; *reliably* = in at least {RELIABLE:.0%} of the
  runs.
- **Seeds**: {s.n_seeds} per eight ({4 * s.n_seeds} runs per condition), seed s of eight k draws
  its teaching, training, plant and input-noise seeds from
  `numpy.random.SeedSequence({s.base_seed}, spawn_key=(k, s))`; every condition of a run uses the
  same four, so comparisons (methods, memories, neighbourhoods, noise levels) are **paired**.
  Mean and 95 % confidence interval (Student t over the runs, half-width shown as ±).

**Why {s.tracking_std_deg:g} deg of tracking noise.** The paper's robot "moves to a neighborhood
of the target position", with no size given. A PUMA 560 repeats a pose to about 0.1 mm (hundredths
of a degree at the joints), so a real arm's error is far smaller; {s.tracking_std_deg:g} deg per
joint (1.2 deg over the six joints) is a deliberately rough walk-through and feedback that is
visible in every figure, yet far below the 22-32 deg between the states. E6 varies it from
{min(s.tracking_grid_deg):g} to {max(s.tracking_grid_deg):g} deg.
"""


def headline(ctx: Context) -> Section:
    """The claims and their verdicts (never folded)."""
    claims = ctx.claims
    s = ctx.result.settings
    verdicts = {c.id: c.verdict for c in claims}
    n_rep = sum(v == "reproduced" for v in verdicts.values())
    return Section(
        "Headline",
        f"Every claim of the paper that our simulation can test, with the measured figures "
        f"and a verdict computed by the rule given with it (section *Claims, rules and "
        f"verdicts*): {n_rep} of {len(claims)} reproduced, "
        f"{sum(v == 'partly' for v in verdicts.values())} partly, "
        f"{sum(v == 'not reproduced' for v in verdicts.values())} not reproduced. "
        f"{counted(s.n_seeds, 'seed')} x 4 eights per condition; angles in degrees.",
        [table("headline", headline_rows(claims), caption="Claims and verdicts", fold=False)],
    )


def protocol(ctx: Context) -> Section:
    """How every run is taught, trained, reproduced and scored."""
    result = ctx.result
    return Section("Protocol", protocol_text(result))


def e1_reproduction(ctx: Context) -> Section:
    """E1: closed-loop reproduction with memory 2 and memory 1 (Fig. 3)."""
    result, figs = ctx.result, ctx.figs
    rows = [r for r in summary.e2_rows(result.tables) if r["memory"] in (1, 2)]
    per = []
    for r in result.tables["E2"]:
        if r["memory"] != 1:
            continue
        per.append(r)
    behaviour = []
    for name in result.eights:
        rs = [r for r in per if r["eight"] == name]
        if not rs:
            continue
        behaviour.append(
            {
                "eight": name,
                "runs": len(rs),
                "whole eight": int(sum(r["whole_eight"] for r in rs)),
                "states in order (max of 7)": int(max(r["in_order"] for r in rs)),
                "reached state 1 or 5": int(sum(r["successor"] for r in rs)),
                "stalled at the crossing": int(sum(r["visited"] <= 1 for r in rs)),
                "one lobe": int(sum(r["lobes"] == 1 for r in rs)),
                "both lobes": int(sum(r["lobes"] == 2 for r in rs)),
                "in order, measured, 3 deg (robot loop)": int(
                    max(r["in_order_measured"] for r in rs)
                ),
            }
        )
    return Section(
        "E1 - closed-loop reproduction with memory 2 and memory 1 (Fig. 3)",
        "Seed 0 of every eight, the closed-loop runs of E2 with memory 2 and 1. Dashed: the "
        'desired end-effector path with its states numbered (the crossing is "0,4"); open '
        "circles: the reproduced path, steps numbered.",
        [
            figs["e1_paths"],
            figs["e1_states_m2"],
            figs["e1_states_m1"],
            table("e1_summary", rows, caption="Memory 1 and 2, mean ± CI over the runs (deg)"),
            table(
                "e1_memory1", behaviour, caption="What memory 1 does, per eight (counts of runs)"
            ),
        ],
    )


def e2_memory(ctx: Context) -> Section:
    """E2: NRMSE against the memory order (Fig. 4a)."""
    figs = ctx.figs
    s = ctx.result.settings
    t = ctx.result.tables
    e2 = summary.e2_rows(t)
    return Section(
        "E2 - NRMSE against the memory order (Fig. 4a)",
        f"Memories {', '.join(map(str, s.memories))}, same teaching, training seed and plant "
        "noise for every memory.",
        [
            figs["e2_memory"],
            table("e2_memory", pooled(e2), caption="Pooled over the four eights"),
            table(
                "e2_memory_per_eight",
                [r for r in e2 if r["eight"] != "all"],
                caption="Per eight",
            ),
            *(
                [
                    "**The teaching protocol of the crossing.** Above, the crossing is "
                    "taught once and its recording reused at the second pass (a pendant "
                    "program stores a point once). Recorded at each pass instead (two "
                    "independent noisy recordings of the same via point, states 1-3 and "
                    "5-7 the same recordings), the tracking noise tells the two crossings "
                    "apart and memory 1 can follow the eight (C1p, C2p). The paper's "
                    "walk-through visits the crossing twice, but its explanation of Fig. "
                    "3b (the current state must be the crossing and the last state "
                    "decides the route) needs the two passes to be one state to the map: "
                    "so it implies the crossing taught once, or recordings as close as a "
                    "real PUMA 560's ~0.1 mm repeatability, far below our 0.5 deg. "
                    "C1 and C2 are judged under that protocol; C1p and C2p say what the "
                    "other gives.",
                    table(
                        "e2_memory_each_pass",
                        pooled(summary.e2_rows(t, "E2_each_pass")),
                        caption="Crossing recorded at each pass, pooled over the eights",
                    ),
                    *(
                        [
                            figs["e1_noise_ratio"],
                            table(
                                "e1_noise_ratio",
                                noise_ratio_cells(t["E1_ratio"]),
                                caption="Memory 1, crossing recorded at each pass: runs in "
                                "sequence by teaching / tracking noise (E1r)",
                            ),
                        ]
                        if t.get("E1_ratio") and "e1_noise_ratio" in figs
                        else []
                    ),
                ]
                if t.get("E2_each_pass")
                else []
            ),
        ],
    )


def e3_noise(ctx: Context) -> Section:
    """E3: NRMSE against the variance of the input noise (Fig. 4b), three readings."""
    figs = ctx.figs
    t = ctx.result.tables
    e3 = summary.e3_rows(t)
    levels = sorted({r["variance_deg2"] for r in t["E3"]})
    noisy = [v for v in levels if v > 0]
    return Section(
        "E3 - NRMSE against the variance of input noise (Fig. 4b)",
        "Gaussian white noise, zero mean, variance sigma^2 (deg^2 per component), added "
        "to the input vector x_in of the model at every step of the closed loop "
        "(`InputNoise`; the measured joints are fed back unchanged). VQTAM with the "
        "paper's settings, the predictive look-up table and CTH (reconstruction) with "
        "memory 2, on the same taught eight and **the same noise draws** (paired). For "
        "scale: the smallest distance between two states of an eight is 22 deg, a standard "
        "deviation of 22 deg per component is a variance of 484 deg^2.",
        [
            figs["e3_noise"],
            table("e3_noise", pooled(e3), caption="Pooled over the four eights"),
            table(
                "e3_vqtam_minus_lookup",
                summary.paired_rows(
                    t["E3"], "method", "VQTAM", "LookupTable", "variance_deg2", noisy
                ),
                caption="Paired difference VQTAM - LookupTable of the NRMSE (deg)",
            ),
            table(
                "e3_vqtam_minus_cth",
                summary.paired_rows(t["E3"], "method", "VQTAM", "CTH", "variance_deg2", noisy),
                caption="Paired difference VQTAM - CTH of the NRMSE (deg)",
            ),
            *(
                [
                    "**Three readings on the same draws.** The closed loop above is the "
                    "headline. The open-loop one-step reading feeds each window of the "
                    "recorded states plus noise and predicts one step (no carry-over); "
                    "the delay-line reading adds the noise once to each measurement and "
                    "keeps it while it moves down the window. Every method sees the same "
                    "draws, and one set of standard-normal draws is rescaled to every "
                    "variance (the same noise seed at each level). Significance in the "
                    "paired tables: paired t-tests, Holm-corrected across the noise "
                    "levels (family-wise 5 %).",
                    figs["e3_readings"],
                    *[
                        table(
                            f"e3_{name}",
                            pooled(summary.e3_rows(t, key)),
                            caption=f"{title}, pooled over the eights",
                        )
                        for name, key, title in (
                            ("one_step", "E3_one_step", "Open-loop one-step"),
                            ("delay_line", "E3_delay_line", "Sensor noise in the delay line"),
                        )
                    ],
                    *[
                        table(
                            f"e3_{name}_vqtam_minus_lookup",
                            summary.paired_rows(
                                t[key],
                                "method",
                                "VQTAM",
                                "LookupTable",
                                "variance_deg2",
                                noisy,
                            ),
                            caption=f"{title}: paired VQTAM - LookupTable (deg)",
                        )
                        for name, key, title in (
                            ("one_step", "E3_one_step", "Open-loop one-step"),
                            ("delay_line", "E3_delay_line", "Sensor noise in the delay line"),
                        )
                    ],
                ]
                if t.get("E3_one_step")
                else []
            ),
        ],
    )


def e4_epochs(ctx: Context) -> Section:
    """E4: Gaussian against rectangular over the training epochs (Fig. 5a)."""
    figs = ctx.figs
    t = ctx.result.tables
    e4 = summary.e4_rows(t)
    return Section(
        "E4 - NRMSE against training epochs, Gaussian vs rectangular (Fig. 5a)",
        "T = epochs x 8 training pairs (625 epochs = the paper's T = 5000); everything else "
        "at the paper's settings; the same training seed for both neighbourhoods.",
        [
            figs["e4_epochs"],
            table("e4_epochs", pooled(e4), caption="Pooled over the four eights"),
            table(
                "e4_bubble_minus_gaussian",
                bubble_minus_gaussian(t["E4"]),
                caption="Paired difference bubble - Gaussian of the NRMSE (deg); "
                "significance Holm-corrected across the epoch counts",
            ),
            *(
                [
                    "**One-step reading and the Gaussian's width.** The paper gives one "
                    "sigma0 for both neighbourhoods; a Gaussian of width sigma0 reaches "
                    "much less far than a bubble of radius sigma0. Below: the same maps "
                    "read one step ahead from the recorded windows, and the Gaussian "
                    "trained at the other width conventions (sigma0 14.43: the bubble's "
                    "variance; 12.5: half its radius) against the bubble's radius 25 (C5's "
                    "'holds under' gives the verdict under each; its details count the "
                    "levels, Holm within each reading).",
                    figs["e4_sigma0"],
                    *[
                        table(
                            f"e4_bubble_minus_gaussian_sigma0_{s0:g}".replace(".", "_"),
                            bubble_minus_gaussian(
                                [r for r in t["E4"] if r["neighborhood"] == "bubble"]
                                + [r for r in t["E4_sigma0"] if r["sigma0"] == s0]
                            ),
                            caption=f"Closed loop: bubble - Gaussian at sigma0 {s0:g} (deg)",
                        )
                        for s0 in sorted({r["sigma0"] for r in t["E4_sigma0"]}, reverse=True)
                    ],
                    table(
                        "e4_bubble_minus_gaussian_one_step",
                        bubble_minus_gaussian(t["E4"], "nrmse_one_step"),
                        caption="One-step: bubble - Gaussian, sigma0 25 (deg)",
                    ),
                ]
                if t.get("E4_sigma0")
                else []
            ),
        ],
    )


def e5_base_joint(ctx: Context) -> Section:
    """E5: retrieved against desired base-joint angle (Fig. 5b)."""
    figs = ctx.figs
    s = ctx.result.settings
    t = ctx.result.tables
    e5 = summary.e5_rows(t)
    err_rows = []
    for nbh, ep in dict.fromkeys((r["neighborhood"], r["epochs"]) for r in e5):
        rs = [
            r for r in t["E5"] if r["neighborhood"] == nbh and r["epochs"] == ep and r["step"] > 0
        ]
        err = np.rad2deg([abs(r["retrieved"] - r["desired"]) for r in rs])
        err_rows.append(
            {
                "neighborhood": nbh,
                "epochs": ep,
                "n": len(rs),
                "mean_abs_error_deg": float(err.mean()),
                "max_abs_error_deg": float(err.max()),
            }
        )
    return Section(
        "E5 - retrieved vs desired base-joint angle (Fig. 5b)",
        f"The base joint (joint 1) of the setpoints of the E4 maps at "
        f"{' and '.join(map(str, s.e5_epochs))} epochs (the paper's T = 5000 is 625 epochs; "
        "fewer epochs shows where the two neighbourhoods differ), mean ± CI over the seeds; "
        "squares: the desired angle. Step 0 is the operator's start.",
        [
            figs["e5_base_joint"],
            table("e5_error", err_rows, caption="Absolute error of the base joint over the steps"),
            table("e5_base_joint", e5, caption="Per eight, step and neighbourhood", show=False),
        ],
    )
