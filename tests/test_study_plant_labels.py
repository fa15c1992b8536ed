"""E6 on MuJoCo says MuJoCo, and a condition that never made a step says so (issue 18:
``vqtam paper --quick --plant mujoco`` printed "dynamic: payload 10 kg: 0 % whole, +nan deg"
and "Mean of empty slice" warnings)."""

import copy
import dataclasses
import warnings

import numpy as np

from vqtam.study.claims import evaluate_claims
from vqtam.study.claims.training import c6a_numbers
from vqtam.study.report.summary import summarize


def _on_mujoco_with_a_stuck_stress_condition(result):
    new = copy.copy(result)
    conds = list(result.settings.robot_conditions)
    ran = {r["condition"] for r in result.tables["E6_robot"]}
    k = max(i for i, c in enumerate(conds) if c.name in ran and c.name != "nominal")
    conds[k] = stress = dataclasses.replace(conds[k], in_rule=False)  # a stress test
    new.settings = dataclasses.replace(
        result.settings, plant="mujoco", robot_conditions=tuple(conds)
    )
    nan = float("nan")

    def stuck(r):
        r = dict(r)
        if r["condition"] == stress.name:  # a following-error trip at the first setpoint
            r.update(n_steps=0, whole_eight=False, in_order=0, between_states=nan)
            r.update(nrmse_setpoints=nan, nrmse_measured=nan, nrmse_retrieval=nan, tracking=nan)
        return r

    new.tables = dict(result.tables)
    new.tables["E6_robot"] = [stuck(r) for r in result.tables["E6_robot"]]
    return new, stress


def test_c6a_labels_the_plant_and_words_a_condition_without_steps(tiny_study):
    result, stress = _on_mujoco_with_a_stuck_stress_condition(tiny_study)
    c6a = next(c for c in evaluate_claims(result) if c.id == "C6a")
    conditions = [c["condition"] for c in c6a.numbers["checks"] if ":" in c["condition"]]
    robot = [c for c in conditions if not c.startswith("tracking")]
    assert robot and all(c.startswith("mujoco: ") for c in robot)
    words = c6a_numbers(result.tables, result.settings)["_stress"]
    assert f"mujoco: {stress.name}: no step made" in words
    assert "nan" not in words


def test_summary_of_runs_without_steps_warns_nothing(tiny_study):
    result, stress = _on_mujoco_with_a_stuck_stress_condition(tiny_study)
    recs = [r for r in result.tables["E6_robot"] if r["condition"] == stress.name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows = summarize(recs, ["condition"])
    assert all(np.isnan(r["between_states_pct"]) for r in rows)


def _report_text(result) -> str:
    from vqtam.report import Figure, Table
    from vqtam.study.report.render import FIGURES, _as_figures
    from vqtam.study.report.write import build_sections

    figs = _as_figures(result, {name: b"" for name in FIGURES})
    sections = build_sections(result, evaluate_claims(result), figs, command="vqtam paper")
    parts = []
    for sec in sections:
        parts += [sec.title, sec.text]
        for item in sec.items:
            if isinstance(item, (Table, Figure)):
                parts.append(item.caption)
            elif isinstance(item, str):
                parts.append(item)
    return "\n".join(parts)


def test_a_mujoco_study_names_its_plant_everywhere_and_counts_seeds_in_words(tiny_study):
    """Issue 18: the MuJoCo study's report said "Dynamic PUMA", "dynamic-PUMA conditions" and
    "1 seeds per eight"; its budget rows and trial labels said "dynamic"."""
    result, _ = _on_mujoco_with_a_stuck_stress_condition(tiny_study)
    result.settings = dataclasses.replace(result.settings, n_dynamic_seeds=1)
    text = _report_text(result)
    assert "MuJoCo PUMA" in text
    assert "dynamic PUMA" not in text.replace("Dynamic", "dynamic")
    assert "dynamic-PUMA" not in text and "1 seeds" not in text
    assert "dynamic runs" not in text and "dynamic with the toolbox" not in text
    # the default study still names the toolbox's dynamic PUMA
    assert "dynamic PUMA" in _report_text(tiny_study)


def test_the_e6_trials_are_labelled_by_their_plant(tiny_study):
    from vqtam.study.runner.run import build_tasks

    for plant in ("dynamic", "mujoco"):
        s = tiny_study.settings.with_plant(plant)
        labels = [t.label for t in build_tasks(s) if "seed" in t.label]
        e6 = [lab for lab in labels if lab.split()[0] in ("dynamic", "mujoco")]
        assert e6 and all(lab.startswith(f"{plant} ") for lab in e6)
