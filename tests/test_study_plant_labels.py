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
