"""benchmarks/same_numbers.py, CI's machine-independence guard: it must see every difference of
the study's results and none of the machine's times (issue 20)."""

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "same_numbers", Path(__file__).resolve().parents[1] / "benchmarks" / "same_numbers.py"
)
same_numbers = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(same_numbers)


def test_a_result_that_differs_in_the_last_bit_is_a_difference():
    a = {"tables": {"E2": [{"nrmse": 0.1, "memory": 2}]}}
    b = {"tables": {"E2": [{"nrmse": 0.1 + 2**-55, "memory": 2}]}}
    assert same_numbers.differences(a, b) == [f"/tables/E2[0]/nrmse: 0.1 against {0.1 + 2**-55!r}"]


def test_times_and_their_shares_are_the_machine_not_the_robot():
    a = {"E6": [{"cpu_s": 1.0, "cpu_share_pct": 10.0, "wall_share_pct": 9.0, "trials": 80}]}
    b = {"E6": [{"cpu_s": 2.0, "cpu_share_pct": 12.0, "wall_share_pct": 8.0, "trials": 80}]}
    assert same_numbers.differences(a, b) == []
    b["E6"][0]["trials"] = 40  # a count is a result
    assert same_numbers.differences(a, b) == ["/E6[0]/trials: 80 against 40"]


def test_the_budget_tables_are_the_machine_not_the_robot():
    # how many trials paid numba's compilation depends on the machine's cache (seen: 2 vs 3)
    a = {"tables": {"budget": [{"experiment": "kernels first", "trials": 2}], "runs_budget": [1]}}
    b = {"tables": {"budget": [{"experiment": "kernels first", "trials": 3}], "runs_budget": []}}
    assert same_numbers.differences(a, b) == []
    b["tables"]["E2"] = [{"memory": 2}]  # the robot's tables still count
    assert same_numbers.differences(a, b) == ["/tables/E2: only in B"]


def test_the_timings_table_is_the_machine_not_the_robot():
    # its parts are named by how the run was laid out (the report's tasks, issue 17)
    a = {"tables": {"timings": [{"part": "verdict stability", "seconds": 1.0}]}}
    b = {"tables": {"timings": [{"part": "claims", "seconds": 0.1}, {"part": "x"}]}}
    assert same_numbers.differences(a, b) == []
