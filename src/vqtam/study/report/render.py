"""Drawing the report's figures and measuring its verdicts' stability, in the worker processes.

After the trials, the report needs two things that only read the study's result: the PNG of
every figure (:data:`FIGURES`) and the bootstrap of the verdicts
(:func:`vqtam.study.claims.stability.bootstrap_verdicts`). :func:`figures_and_stability` runs
both as one round of tasks on the study's joblib workers (:func:`vqtam.study.runner.sweep.
run_trials`): one task per figure and one per part of the resamples, the longest first, so
that the two workers stay busy until the end. Before, the parent ran the bootstrap alone while
the workers waited (the report's former "verdict stability" part) and then drew the figures
in two fixed groups.

The result goes to the workers once: it is pickled to a private temporary file and each
worker loads it at its first task (:func:`_study`), not with every task (the full study's
result is about 3 MB, ``len(pickle.dumps(result))``, and a tenth of a second of CPU to
unpickle in each task otherwise). What the tasks return does not depend on where
they ran: a figure is drawn alone in its own style context, and resample b draws from its own
random stream whichever part it is in, so the report is the same with 1 or N jobs.
"""

from __future__ import annotations

import itertools
import os
import pickle
import tempfile
from typing import Any

from ...report import Figure
from ..runner import budget
from . import figure_style
from . import figures as F
from . import figures_beyond as FB
from . import figures_readings as FR

__all__ = [
    "FIGURES",
    "build_figures",
    "figures_and_stability",
    "render_figures",
]

#: The report's figures: name -> (function of :mod:`vqtam.study.report.figures`, keyword arguments,
#: caption, dpi). Captions may use ``{eight}`` (the eight of the arm figures) and ``{plant}``
#: (the plant of E6's robot conditions, :attr:`~vqtam.study.settings.StudySettings.plant_name`).
FIGURES: dict[str, tuple[Any, dict, str, int]] = {
    "e1_paths": (
        F.e1_paths,
        {},
        "Fig. 3 as paths: memory 2 (left) reproduces every eight, memory 1 (right) does not "
        "(seed 0; numbers: the desired states, and the reproduction's steps where a number "
        "has room, so a place visited again keeps the step of its first visit).",
        figure_style.DPI,
    ),
    "e1_states_m2": (
        F.e1_states,
        {"memory": 2},
        "Fig. 3a: {eight}, memory 2, states 0-8 in the closed loop.",
        figure_style.DPI,
    ),
    "e1_states_m1": (
        F.e1_states,
        {"memory": 1},
        "Fig. 3b: {eight}, memory 1, states 0-8 in the closed loop.",
        figure_style.DPI,
    ),
    "e2_memory": (F.e2_memory, {}, "Fig. 4a: NRMSE against the memory order.", figure_style.DPI),
    "e1_noise_ratio": (
        FR.e1_noise_ratio,
        {},
        "E1r: memory 1 with the crossing recorded at each pass, runs in the eight's sequence "
        "against the teaching noise of the recording and the tracking noise of the loop.",
        figure_style.DPI,
    ),
    "e3_noise": (
        F.e3_noise,
        {},
        "Fig. 4b: NRMSE against the variance of the input noise "
        "(deg^2, square-root axis), three methods on paired noise.",
        figure_style.DPI,
    ),
    "e3_readings": (
        FR.e3_readings,
        {},
        "E3's three readings on the same draws, square-root variance axis (tick labels: the "
        "variance in deg^2, and on their second line the 6-joint noise norm sigma sqrt(6) as a "
        "fraction of the smallest distance between states; unlabelled ticks: the grid's other "
        "variances; dashed: the edge of C3's judged range).",
        figure_style.DPI,
    ),
    "e4_epochs": (F.e4_epochs, {}, "Fig. 5a: NRMSE against training epochs.", figure_style.DPI),
    "e4_sigma0": (
        FR.e4_sigma0,
        {},
        "E4 by the Gaussian's width convention: the bubble (radius 25) against the Gaussian at "
        "sigma0 25, 14.43 and 12.5 (matched radius, variance, half-width); closed loop and "
        "one-step.",
        figure_style.DPI,
    ),
    "e5_base_joint": (
        F.e5_base_joint,
        {},
        "Fig. 5b: retrieved vs desired base-joint angle.",
        figure_style.DPI,
    ),
    "e6_robot": (
        F.e6_robot,
        {},
        "E6: {plant} conditions and tracking noise.",
        figure_style.DPI,
    ),
    "e6_training": (
        F.e6_training,
        {},
        "E6: training parameters one at a time (lines: NRMSE; "
        "squares: share of runs reproducing the whole eight).",
        figure_style.DPI,
    ),
    "e8_stretch": (
        FB.e8_from_result,
        {},
        "E8: runs in order against memory per stretch length L (left; VQTAM solid, look-up "
        "table dotted, on top of each other where equal) and the smallest memory against L "
        "with the prediction L + 1 (right).",
        figure_style.DPI,
    ),
    "e9_recovery": (
        FB.e9_from_result,
        {},
        "E9: runs back on the eight from a perturbed start (left, bars; dots: at the state an "
        "undisturbed start would be at) and the setpoints it took (right).",
        figure_style.DPI,
    ),
}


#: CPU seconds to draw and render each figure (quick study, 2-core test machine, measured
#: with ``render_figures([name], result)``): only the order of the tasks (longest first)
#: depends on them. A figure not listed counts as 0.5 s.
FIGURE_CPU_S = {
    "e1_states_m1": 1.2,
    "e1_paths": 1.2,
    "e5_base_joint": 1.1,
    "e6_training": 1.0,
    "e1_states_m2": 0.9,
    "e3_readings": 0.65,
    "e4_epochs": 0.47,
    "e6_robot": 0.47,
    "e8_stretch": 0.46,
    "e9_recovery": 0.44,
    "e4_sigma0": 0.42,
    "e2_memory": 0.40,
    "e3_noise": 0.37,
    "e1_noise_ratio": 0.24,
}

#: CPU seconds of one bootstrap resample per seed of the study (full study: about 0.13 s per
#: resample at 20 seeds), and the CPU seconds a part of the resamples aims at.
RESAMPLE_CPU_S_PER_SEED = 0.0067
PART_CPU_S = 1.0

#: The rows of the report's budget table for its own tasks.
FIGURES_ROW = "report: figures"
STABILITY_ROW = "report: verdict stability"


def render_figures(names, result: Any) -> list[bytes]:
    """Draw and render the named figures as PNG bytes (in this process)."""
    import io

    import matplotlib.style

    figure_style._import_toolbox_backend()
    out = []
    for name in names:
        fn, kwargs, _, dpi = FIGURES[name]
        with matplotlib.style.context(figure_style.STYLE):
            fig = fn(result, **kwargs)
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi)  # constrained layout: no tight bbox pass
        fig.clear()
        out.append(buf.getvalue())
    return out


def _as_figures(result: Any, pngs: dict[str, bytes]) -> dict[str, Figure]:
    eight = result.eights[result.settings.figure_eight]
    plant = result.settings.plant_name
    return {
        name: Figure(name, pngs[name], caption.format(eight=eight, plant=plant), dpi)
        for name, (_, _, caption, dpi) in FIGURES.items()
    }


def build_figures(result: Any, n_jobs: int = 1) -> dict[str, Figure]:
    """Every figure of the report, rendered (``n_jobs`` > 1: in that many joblib processes)."""
    if n_jobs > 1:
        return figures_and_stability(result, {}, 0, n_jobs)[0]
    names = list(FIGURES)
    return _as_figures(result, dict(zip(names, render_figures(names, result), strict=True)))


# --------------------------------------------------------------------------- the workers' side
_LOADED: dict[str, Any] = {}  # in a worker: path -> the study result loaded from it (the last)


def _study(path: str) -> Any:
    """The study result pickled at ``path``, loaded once per process."""
    if path not in _LOADED:
        _LOADED.clear()
        with open(path, "rb") as f:
            _LOADED[path] = pickle.load(f)  # our own file, written by figures_and_stability
    return _LOADED[path]


def _figure_task(path: str, name: str) -> dict[str, Any]:
    return {"figures": {name: render_figures([name], _study(path))[0]}}


def _stability_task(path: str, observed: dict[str, str], start: int, stop: int) -> dict:
    from ..claims.stability import resample_verdicts

    return {"tally": resample_verdicts(_study(path), observed, range(start, stop))}


def _parts(n_resamples: int, n_seeds: int) -> list[tuple[int, int]]:
    """Consecutive ranges of the resamples of about :data:`PART_CPU_S` CPU seconds each."""
    if n_resamples <= 0:
        return []
    cpu = n_resamples * max(n_seeds, 1) * RESAMPLE_CPU_S_PER_SEED
    k = max(1, min(n_resamples, round(cpu / PART_CPU_S)))
    edges = [round(i * n_resamples / k) for i in range(k + 1)]
    return list(itertools.pairwise(edges))


def figures_and_stability(
    result: Any, observed: dict[str, str], n_resamples: int, n_jobs: int
) -> tuple[dict[str, Figure], Any, list[dict]]:
    """Every figure and the bootstrap's tally, as one round of tasks on ``n_jobs`` workers.

    Parameters
    ----------
    result : StudyResult
    observed : dict of str -> str
        Claim id -> its verdict (what the resamples' verdicts are compared with).
    n_resamples : int
        Bootstrap resamples (0: none).
    n_jobs : int
        Worker processes (joblib); 1 runs every task here, in the same order.

    Returns
    -------
    figures : dict of str -> Figure
        As :func:`build_figures`.
    tally : Tally
        Of resamples ``0 .. n_resamples - 1`` in order (``tally.stabilities(observed)`` is
        :func:`~vqtam.study.claims.stability.bootstrap_verdicts`'s answer).
    budget : list of dict
        One record per task (:mod:`vqtam.study.runner.budget`): rows :data:`FIGURES_ROW`
        and :data:`STABILITY_ROW` of the report's budget table.
    """
    from ..runner.sweep import Task, run_trials

    fd, path = tempfile.mkstemp(prefix="vqtam-study-", suffix=".pickle")
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(result, f, protocol=pickle.HIGHEST_PROTOCOL)
        parts = _parts(int(n_resamples), int(getattr(result.settings, "n_seeds", 1)))
        part_cpu = [(b - a) * result.settings.n_seeds * RESAMPLE_CPU_S_PER_SEED for a, b in parts]
        tasks = [
            (FIGURE_CPU_S.get(n, 0.5), Task(budget.timed(FIGURES_ROW, _figure_task),
                                           {"path": path, "name": n}, n))
            for n in FIGURES
        ] + [
            (c, Task(budget.timed(STABILITY_ROW, _stability_task),
                     {"path": path, "observed": dict(observed), "start": a, "stop": b},
                     f"resamples {a}-{b - 1}"))
            for (a, b), c in zip(parts, part_cpu, strict=True)
        ]  # fmt: skip
        tasks.sort(key=lambda ct: -ct[0])  # longest first (stable: ties keep this order)
        done = run_trials([t for _, t in tasks], n_jobs=n_jobs)
    finally:
        os.unlink(path)
        _LOADED.pop(path, None)
    pngs: dict[str, bytes] = {}
    tallies: dict[int, Any] = {}
    records: list[dict] = []
    for (_, task), res in zip(tasks, done, strict=True):
        pngs.update(res.get("figures", {}))
        if "tally" in res:
            tallies[task.kwargs["start"]] = res["tally"]
        records.extend(res["budget"])
    from ..claims.stability import resample_verdicts

    tally = resample_verdicts(result, observed, range(0))  # no resample: every share 1.0
    for start in sorted(tallies):
        tally = tally.merge(tallies[start])
    return _as_figures(result, pngs), tally, records
