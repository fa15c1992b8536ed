"""The study's time budget: per-experiment laps, numba's compile time on its own row, and the
kernel groups compiled before the trials covering every kernel the trials use."""

import os
import subprocess
import sys
import textwrap

import pytest

from vqtam.study import budget
from vqtam.study.runner.precompile import GROUPS, compile_group


def test_laps_book_each_stretch_to_its_name_and_add_repeated_names():
    laps = budget.Laps()
    sum(range(200_000))
    laps.lap("a")
    laps.lap("b")
    sum(range(200_000))
    laps.lap("a")
    recs = {r["experiment"]: r for r in laps.records({"trial": "t"})}
    assert set(recs) == {"a", "b"}
    assert recs["a"]["cpu_s"] > recs["b"]["cpu_s"] >= 0.0
    assert recs["a"]["trial"] == "t" and recs["a"]["wall_s"] > 0.0


def test_numba_compilation_is_booked_apart_from_the_experiment():
    from numba import njit

    @njit(cache=False)
    def fresh(x):  # a kernel nobody compiled: its first call compiles it
        return x * 2.5 + 1.0

    laps = budget.Laps()
    fresh(1.0)
    laps.lap("E0")
    recs = {r["experiment"]: r for r in laps.records({})}
    assert recs[budget.COMPILATION]["cpu_s"] > 0.01
    assert recs["E0"]["cpu_s"] < recs[budget.COMPILATION]["cpu_s"]
    laps2 = budget.Laps()
    fresh(2.0)  # compiled now: nothing to book
    laps2.lap("E0")
    assert [r["experiment"] for r in laps2.records({})] == ["E0"]


def test_summary_sums_over_trials_shares_add_up_and_compilation_comes_last():
    recs = [
        {"experiment": budget.COMPILATION, "wall_s": 1.0, "cpu_s": 1.0},
        {"experiment": "E2", "wall_s": 2.0, "cpu_s": 1.0},
        {"experiment": "E3", "wall_s": 1.0, "cpu_s": 1.0},
        {"experiment": "E2", "wall_s": 4.0, "cpu_s": 1.0},
    ]
    rows = budget.summarize(recs)
    assert [r["experiment"] for r in rows] == ["E2", "E3", budget.COMPILATION]
    assert rows[0]["cpu_s"] == 2.0 and rows[0]["wall_s"] == 6.0 and rows[0]["trials"] == 2
    assert sum(r["cpu_share_pct"] for r in rows) == pytest.approx(100.0)
    assert rows[0]["wall_share_pct"] == pytest.approx(75.0)
    assert budget.summarize([]) == []


def test_the_study_times_every_experiment_and_the_report_shows_the_shares(tiny_study):
    from vqtam.report import Table
    from vqtam.study import report_beyond
    from vqtam.study.report.tables import Context

    names = {r["experiment"] for r in tiny_study.tables["budget"]}
    assert {
        "E1/E2 memory",
        "E1/E2 memory, crossing at each pass",
        "E3 noise (three readings)",
        "E4/E5 epochs",
        "E4 Gaussian widths",
        "E6 training and tracking, E7",
        "E6 dynamic PUMA",  # the plant of the default study (settings.plant_name)
        "E8 stretch",
        "E9 recovery",
    } <= names
    sec = report_beyond.settings(Context(tiny_study, [], {}))
    (shown,) = [t for t in sec.items if isinstance(t, Table) and t.name == "budget"]
    assert "Where the time went" in shown.caption and "report's own tasks" in shown.caption
    cols, rows = shown.normalised()
    assert {"experiment", "cpu_s", "cpu_share_pct", "wall_s", "wall_share_pct"} <= set(cols)
    assert len(rows) == len(names)


def test_an_unknown_kernel_group_names_the_valid_ones():
    with pytest.raises(ValueError, match="winner, llm.*'nope'"):
        compile_group("nope")


@pytest.mark.slow
def test_the_groups_compile_every_kernel_the_trials_use(tmp_path):
    """With an empty numba cache, after the groups a kinematic trial, an E9 trial and a
    dynamic PUMA move compile nothing (they load every kernel from the cache the groups wrote), in a fresh process."""
    probe = textwrap.dedent(
        """
        from numba.core import event
        from vqtam.study import StudySettings, e9_recovery
        from vqtam.study.experiments.paper import kinematic_unit
        from vqtam.study.runner.precompile import GROUPS, compile_group
        from vqtam.study.runner.sweep import run_trials
        for g in GROUPS:
            compile_group(g)
        names = []
        class L(event.Listener):
            def on_start(self, ev):
                pass
            def on_end(self, ev):
                names.append(ev.data["dispatcher"].py_func.__name__)
        event.register("numba:compile", L())
        s = StudySettings.tiny()
        kinematic_unit(s, 1, 0)
        run_trials(e9_recovery.study_tasks(s)[:1])
        from vqtam.robot import DynamicPuma  # E6's plant: its move compiled by "llm"
        DynamicPuma(settle_time=0.003).command(DynamicPuma().read().q + 0.01)
        print("COMPILED", sorted(set(names)))
        """
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    done = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    )
    assert "COMPILED []" in done.stdout, done.stdout[-2000:]
    assert GROUPS == ("winner", "llm")
