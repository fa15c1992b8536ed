"""Each experiment on tiny settings returns well-formed records."""

import numpy as np
import pytest

from vqtam.robot import EIGHT_NAMES, get_eight
from vqtam.study import StudySettings
from vqtam.study.experiments.paper import dynamic_unit, kinematic_unit, n_training_pairs

TINY = StudySettings.tiny()
MEASURES = {"nrmse_setpoints", "nrmse_measured", "nrmse_retrieval", "in_order", "whole_eight"}


@pytest.fixture(scope="module")
def unit():
    return kinematic_unit(TINY, 2, 0)


def _check(records, n, keys):
    assert len(records) == n
    for r in records:
        assert keys <= set(r), keys - set(r)
        assert r["eight"] == EIGHT_NAMES[2] and r["seed"] == 0
        if "nrmse_setpoints" in r:
            assert r["completed"] and np.isfinite(r["nrmse_setpoints"])
            assert 0 <= r["in_order"] <= 7


def test_e1_e2_one_record_per_memory_and_memory_2_reproduces(unit):
    _check(unit["E2"], len(TINY.memories), MEASURES | {"memory"})
    by = {r["memory"]: r for r in unit["E2"]}
    assert by[2]["whole_eight"] and not by[1]["whole_eight"]
    assert set(unit["traces"]) == {1, 2}  # seed 0 keeps the runs for the figures
    tr = unit["traces"][2]
    assert tr["joints"].shape == (TINY.n_steps + 1, 6) and tr["ee"].shape == (TINY.n_steps, 3)


def test_e3_every_method_at_every_variance(unit):
    _check(unit["E3"], 3 * len(TINY.noise_variances_deg2), MEASURES | {"method", "variance_deg2"})
    clean = {r["method"]: r for r in unit["E3"] if r["variance_deg2"] == 0}
    assert set(clean) == {"VQTAM", "LookupTable", "CTH"}
    assert all(r["whole_eight"] for r in clean.values())
    vq = next(r for r in unit["E2"] if r["memory"] == 2)
    assert clean["VQTAM"]["nrmse_setpoints"] == vq["nrmse_setpoints"]  # the same run


def test_e4_e5_both_neighbourhoods_at_every_epoch_count(unit):
    _check(unit["E4"], 2 * len(TINY.epochs), MEASURES | {"neighborhood", "epochs", "n_iter"})
    assert {r["n_iter"] for r in unit["E4"]} == {8 * e for e in TINY.epochs}
    e5 = unit["E5"]
    assert len(e5) == 2 * len(TINY.e5_epochs) * (TINY.n_steps + 1)
    assert {"step", "desired", "retrieved"} <= set(e5[0])
    paper = [r for r in e5 if r["neighborhood"] == "bubble" and r["epochs"] == 625]
    err = max(abs(r["retrieved"] - r["desired"]) for r in paper)
    assert np.rad2deg(err) < 3.0  # the paper's map retrieves the base joint within the noise


def test_e6_training_and_tracking_records(unit):
    n = sum(len(v) for _, v in TINY.training_grid)
    _check(unit["E6_training"], n, MEASURES | {"parameter", "value", "paper_value", "in_rule"})
    _check(unit["E6_tracking"], len(TINY.tracking_grid_deg), MEASURES | {"tracking_std_deg"})
    assert all(r["in_rule"] for r in unit["E6_training"])  # 0.45 and 25 are within 2x


def test_e7_costs(unit):
    _check(unit["E7"], 3, {"method", "fit_s", "step_s", "learned_bytes", "n_training_parameters"})
    by = {r["method"]: r for r in unit["E7"]}
    assert by["VQTAM"]["n_training_parameters"] == 2 and by["CTH"]["n_training_parameters"] == 6
    assert by["LookupTable"]["learned_bytes"] < by["VQTAM"]["learned_bytes"]
    assert all(r["fit_s"] > 0 and r["step_s"] > 0 for r in unit["E7"])


def test_the_dynamic_part_of_e6():
    out = dynamic_unit(TINY, 2, 0)
    _check(out["E6_robot"], len(TINY.robot_conditions), MEASURES | {"condition", "in_rule"})
    assert out["settle_check"] == []
    nominal = out["E6_robot"][0]
    assert nominal["condition"] == "nominal"
    assert nominal["in_order"] == TINY.dynamic_steps == 4  # half a lap: states 1, 2, 3, 0


def test_a_unit_is_a_function_of_its_seeds():
    a, b = kinematic_unit(TINY, 1, 1), kinematic_unit(TINY, 1, 1)
    for key in ("E2", "E3", "E4", "E6_training"):
        assert a[key] == b[key]
    c = kinematic_unit(TINY, 1, 0)
    assert a["E2"][1]["nrmse_setpoints"] != c["E2"][1]["nrmse_setpoints"]


def test_an_eight_has_eight_training_pairs_whatever_the_memory():
    joints = get_eight("saddle_3d").joints
    assert [n_training_pairs(joints, m) for m in (1, 2, 6)] == [8, 8, 8]


def test_the_extra_readings_have_their_tables(unit):
    n_mem, n_var = len(TINY.memories), len(TINY.noise_variances_deg2)
    _check(unit["E2_each_pass"], n_mem, MEASURES | {"memory", "lobes_retraced", "in_sequence"})
    _check(unit["E3_delay_line"], 3 * n_var, MEASURES | {"method", "variance_deg2"})
    assert len(unit["E3_one_step"]) == 3 * n_var
    assert all({"nrmse_setpoints", "whole_eight"} <= set(r) for r in unit["E3_one_step"])
    n_s0 = len(TINY.gaussian_sigma0s) * len(TINY.gaussian_sigma0_epochs)
    _check(unit["E4_sigma0"], n_s0, MEASURES | {"sigma0"})
    assert all("nrmse_one_step" in r for r in unit["E4"] + unit["E4_sigma0"])
    # the noise-free rows of the delay-line reading are the headline's runs
    clean = [r for r in unit["E3_delay_line"] if r["variance_deg2"] == 0]
    head = [r for r in unit["E3"] if r["variance_deg2"] == 0]
    assert [r["nrmse_setpoints"] for r in clean] == [r["nrmse_setpoints"] for r in head]
