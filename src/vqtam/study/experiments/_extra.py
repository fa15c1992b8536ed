"""What the study's own experiments (E8, E9) share: trials keyed by table, flat records.

Each of :mod:`vqtam.study.experiments.e8_stretch` and :mod:`vqtam.study.experiments.e9_recovery`
defines one trial
function returning a list of records; the study's :func:`~vqtam.study.runner.run.run_study`
collects
trial results as ``{table: records}``, which :func:`keyed` provides.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..runner.sweep import Task, run_trials

__all__ = [
    "as_study_tasks",
    "keyed",
    "records_of",
    "run_records",
    "trial_kwargs",
]


def keyed(key: str, fn: Callable[..., list], kwargs: dict[str, Any]) -> dict[str, list]:
    """``{key: fn(**kwargs)}``: a trial's records under its table's name."""
    return {key: fn(**kwargs)}


def as_study_tasks(key: str, tasks: Sequence[Task]) -> list[Task]:
    """The same trials, returning ``{key: records}`` as the study's trials do."""
    return [Task(keyed, {"key": key, "fn": t.fn, "kwargs": t.kwargs}, t.label) for t in tasks]


def records_of(tasks: Sequence[Task], n_jobs: int = 1) -> list[dict[str, Any]]:
    """Run the trials (:func:`~vqtam.study.runner.sweep.run_trials`) and concatenate their
    records."""
    return [r for chunk in run_trials(tasks, n_jobs=n_jobs) for r in chunk]


def trial_kwargs(
    settings: Any, study_model: Sequence, tracking_std_deg: float, base_seed: int
) -> dict[str, Any]:
    """The keyword arguments every trial of E8 and E9 takes besides its own index and seed."""
    return {
        "settings": settings,
        "study_model": tuple(study_model),
        "tracking_std_deg": tracking_std_deg,
        "base_seed": base_seed,
    }


def run_records(
    make_tasks: Callable[..., list[Task]],
    settings: Any,
    study_model: Sequence | None,
    n_jobs: int,
    tracking_std_deg: float,
    base_seed: int,
) -> list[dict[str, Any]]:
    """Build an experiment's trials (VQTAM with the paper's settings unless ``study_model``
    says otherwise), run them and return their records in trial order."""
    from ..settings import PAPER_MODEL

    model = tuple(PAPER_MODEL.items()) if study_model is None else tuple(study_model)
    return records_of(make_tasks(settings, model, tracking_std_deg, base_seed), n_jobs)
