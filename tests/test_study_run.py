"""run_study: every table, the same numbers serially, with joblib and on Dask."""

import numpy as np
import pytest

from vqtam.study import StudySettings, run_study
from vqtam.study.runner.run import DETERMINISTIC_TABLES, build_tasks


def test_tiny_study_has_every_table(tiny_study):
    s = tiny_study.settings
    n_runs = 4 * s.n_seeds
    t = tiny_study.tables
    assert len(t["E2"]) == n_runs * len(s.memories)
    assert len(t["E3"]) == n_runs * 3 * len(s.noise_variances_deg2)
    assert len(t["E4"]) == n_runs * 2 * len(s.epochs)
    assert len(t["E6_robot"]) == 4 * s.n_dynamic_seeds * len(s.robot_conditions)
    assert len(t["E7"]) == 4 * s.cost_seeds * 3
    assert set(tiny_study.traces) == set(tiny_study.eights)
    assert tiny_study.compute_s > 0 and tiny_study.backend.startswith("serial")
    assert tiny_study.versions["numpy"] == np.__version__


def test_tasks_put_the_long_dynamic_trials_first():
    tasks = build_tasks(StudySettings.tiny())
    # then the short trials of E8 (one plane, one seed) and E9 (four eights, one seed)
    assert [t.label.split()[0] for t in tasks] == (
        ["dynamic"] * 4 + ["kinematic"] * 8 + ["E8"] + ["E9"] * 4 + ["CTH"] * 4 + ["E1r"] * 4
    )


def _same(a, b):
    assert a.deterministic() == b.deterministic()
    for name in a.traces:
        for memory in (1, 2):
            for key, arr in a.traces[name][memory].items():
                np.testing.assert_array_equal(arr, b.traces[name][memory][key])


def test_dask_and_serial_results_agree(tiny_study):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as cluster:  # in-process threads (process workers would take seconds to start)
        result = run_study(tiny_study.settings, dask_scheduler=cluster.scheduler_address)
    assert result.backend.startswith("dask")
    _same(result, tiny_study)


def test_joblib_and_serial_results_agree(tiny_study):
    result = run_study(tiny_study.settings, n_jobs=2)
    assert result.backend == "joblib, 2 processes"
    _same(result, tiny_study)
    assert set(DETERMINISTIC_TABLES) < set(result.tables)


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_jobs must be a positive number"):
        run_study(StudySettings.tiny(), n_jobs=0)
    with pytest.raises(ValueError, match="n_seeds must be an integer >= 1"):
        run_study(StudySettings(n_seeds=0))
