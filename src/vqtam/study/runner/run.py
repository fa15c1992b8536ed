"""Run the whole paper study: build the trials, run them (serially, joblib or Dask), collate.

>>> from vqtam.study import StudySettings, run_study
>>> result = run_study(StudySettings.tiny())          # doctest: +SKIP
>>> sorted(result.tables)                              # doctest: +SKIP
['E2', 'E3', 'E4', 'E5', 'E6_robot', 'E6_tracking', 'E6_training', 'E7', 'settle_check']
"""

from __future__ import annotations

import platform
import sys
import time
from dataclasses import dataclass, field

from ..._validation import check_int
from ..experiments import cth_rule, e1_noise_ratio, e8_stretch, e9_recovery
from ..experiments.paper import UNIT_TABLES, dynamic_unit, kinematic_unit
from ..settings import StudySettings
from . import budget
from .precompile import GROUPS, compile_group
from .sweep import Task, run_trials

__all__ = [
    "DETERMINISTIC_TABLES",
    "TIMING_FIELDS",
    "StudyResult",
    "build_tasks",
    "run_study",
    "software_versions",
]

#: Fields that are wall-clock times (differ from run to run; everything else is reproducible).
TIMING_FIELDS = ("fit_s", "step_s")

#: Tables whose every field is a function of the settings and seeds alone.
DETERMINISTIC_TABLES = tuple(
    t
    for t in (*UNIT_TABLES, "E6_robot", "settle_check", "E8", "E9", "CTH_rule", "E1_ratio")
    if t != "E7"
)


@dataclass
class StudyResult:
    """The records of every experiment and how they were obtained.

    Attributes
    ----------
    settings : StudySettings
    tables : dict of str -> list of dict
        Records per experiment (see :mod:`vqtam.study.experiments.paper`), radians, in trial order.
    traces : dict
        ``traces[eight_name][memory]``: the seed-0 closed-loop runs of memory 1 and 2
        (``joints`` (n + 1, 6) rad with the start, ``setpoints`` (n, 6), ``ee`` (n, 3) m).
    eights : list of str
    compute_s : float
        Wall time of the trials, seconds.
    backend : str
        ``"serial"``, ``"joblib (N processes)"`` or ``"dask (ADDRESS)"``.
    versions : dict of str -> str
    """

    settings: StudySettings
    tables: dict[str, list[dict]]
    traces: dict[str, dict]
    eights: list[str]
    compute_s: float = 0.0
    backend: str = "serial"
    versions: dict[str, str] = field(default_factory=dict)

    def deterministic(self) -> dict[str, list[dict]]:
        """The tables without wall-clock fields: identical for identical settings."""
        out = {k: self.tables[k] for k in DETERMINISTIC_TABLES if k in self.tables}
        out["E7"] = [
            {k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in self.tables["E7"]
        ]
        return out


def build_tasks(settings: StudySettings) -> list[Task]:
    """The trials of a study: the dynamic ones (longest) first, then one per (eight, seed),
    then the short trials of E8 (one per plane and seed), E9 (one per eight and seed) and
    the CTH-rule check (one per eight, :mod:`vqtam.study.experiments.cth_rule`)."""
    from ...robot import EIGHT_NAMES

    tasks = []
    if settings.robot_conditions:
        for seed in range(settings.n_dynamic_seeds):
            for k, name in enumerate(EIGHT_NAMES):
                tasks.append(
                    Task(
                        dynamic_unit,
                        {"settings": settings, "eight_index": k, "seed": seed},
                        f"{settings.plant} {name} seed {seed}",
                    )
                )
    for seed in range(settings.n_seeds):
        for k, name in enumerate(EIGHT_NAMES):
            tasks.append(
                Task(
                    kinematic_unit,
                    {"settings": settings, "eight_index": k, "seed": seed},
                    f"kinematic {name} seed {seed}",
                )
            )
    for name, extra in (
        ("E8 stretch", e8_stretch.study_tasks(settings)),
        ("E9 recovery", e9_recovery.study_tasks(settings)),
        ("CTH rule", cth_rule.study_tasks(settings)),
        ("E1r noise ratio", e1_noise_ratio.study_tasks(settings)),
    ):
        tasks += [Task(budget.timed(name, t.fn), t.kwargs, t.label) for t in extra]
    return tasks


def software_versions() -> dict[str, str]:
    """Versions of Python and of the packages the study runs on."""
    from importlib import metadata

    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for dist in (
        "vqtam",
        "numpy",
        "scipy",
        "numba",
        "scikit-learn",
        "matplotlib",
        "roboticstoolbox-python",
        "spatialmath-python",
        "joblib",
        "dask",
        "distributed",
        "tqdm",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            if dist == "vqtam":
                from ..._version import __version__

                out[dist] = f"{__version__} (source tree)"
            else:
                out[dist] = "not installed"
    return out


def run_study(
    settings: StudySettings | None = None,
    *,
    n_jobs: int = 1,
    dask_scheduler: str | None = None,
    progress: bool = False,
) -> StudyResult:
    """Run every experiment of the paper study.

    Parameters
    ----------
    settings : StudySettings, optional
        Default :meth:`StudySettings.default` (20 seeds).
    n_jobs : int, default=1
        Worker processes (joblib); 1 runs in this process.
    dask_scheduler : str, optional
        Run the trials on this Dask scheduler instead (same results as the serial run).
    progress : bool, default=False
        A tqdm progress bar on stderr.

    Returns
    -------
    StudyResult
    """
    from ...robot import EIGHT_NAMES

    settings = (settings or StudySettings.default()).check()
    n_jobs = check_int(n_jobs, "n_jobs", minimum=-1)
    if n_jobs == 0:
        raise ValueError("n_jobs must be a positive number of processes or -1, got 0")
    tasks = build_tasks(settings)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(tasks), desc="paper study", unit="trial", file=sys.stderr)
    t0 = time.perf_counter()
    warm: list = []
    try:
        if n_jobs != 1 and dask_scheduler is None:
            # compile the kernels once, one group per worker, before any trial needs them
            warm = run_trials(
                [
                    Task(budget.timed("kernels first", compile_group), {"name": g}, g)
                    for g in GROUPS
                ],
                n_jobs=n_jobs,
            )
        results = run_trials(
            tasks,
            n_jobs=n_jobs,
            dask_scheduler=dask_scheduler,
            progress=bar.update if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    compute_s = time.perf_counter() - t0
    tables: dict[str, list[dict]] = {
        k: []
        for k in (
            *UNIT_TABLES,
            "E6_robot",
            "settle_check",
            "E8",
            "E9",
            "CTH_rule",
            "E1_ratio",
            "budget",
        )
    }
    traces: dict[str, dict] = {}
    for res in warm:
        tables["budget"].extend(res["budget"])
    for task, res in zip(tasks, results, strict=True):
        for key, value in res.items():
            if key == "traces":
                if value:
                    name = EIGHT_NAMES[task.kwargs["eight_index"]]
                    traces[name] = value
            else:
                tables[key].extend(value)
    if dask_scheduler:
        backend = f"dask ({dask_scheduler})"
    elif n_jobs == 1:
        backend = "serial (this process)"
    else:
        backend = f"joblib, {n_jobs if n_jobs > 0 else 'all'} processes"
    return StudyResult(
        settings=settings,
        tables=tables,
        traces=traces,
        eights=list(EIGHT_NAMES),
        compute_s=compute_s,
        backend=backend,
        versions=software_versions(),
    )
