"""The paper-study report: headline, protocol, E1-E7, the claims with their rules, the limits.

:func:`write_study_report` turns a :class:`~vqtam.study.runner.run.StudyResult` into a report
folder
through the generic writer :func:`vqtam.report.write_report` (self-contained HTML, Markdown,
PNG figures, CSV tables, numbers.json; written atomically). Everything shown is computed from
the result: the verdicts by :func:`vqtam.study.claims.evaluate_claims`.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from ...report import Figure, Section, write_report
from ..claims import Claim, evaluate_claims
from . import beyond as B
from . import figure_style
from . import figures as F
from . import figures_beyond as FB
from . import figures_readings as FR
from . import paper as P
from .tables import Context, headline_rows, raw_tables

__all__ = [
    "FIGURES",
    "build_figures",
    "build_sections",
    "headline_rows",
    "raw_tables",
    "render_figures",
    "write_study_report",
]


#: The report's sections, in order: each ``section(ctx) -> Section | None``.
SECTIONS = (
    P.headline,
    P.protocol,
    P.e1_reproduction,
    P.e2_memory,
    P.e3_noise,
    P.e4_epochs,
    P.e5_base_joint,
    B.e6_robustness,
    B.e7_costs,
    B.e8_stretch_section,
    B.e9_recovery_section,
    B.claims_section,
    B.limits,
    B.settings,
)


def build_sections(
    result: Any,
    claims: list[Claim],
    figs: dict[str, Figure],
    *,
    command: str,
    timings: dict[str, float] | None = None,
) -> list[Section]:
    """The report's sections (see the module docstring)."""
    ctx = Context(result, claims, figs, command, dict(timings or {}))
    return [sec for sec in (fn(ctx) for fn in SECTIONS) if sec is not None]


#: The report's figures: name -> (function of :mod:`vqtam.study.report.figures`, keyword arguments,
#: caption, dpi). Captions may use ``{eight}`` (the eight of the arm figures).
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
        "E6: dynamic-PUMA conditions and tracking noise.",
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

# Two groups of about equal rendering time (measured), one per worker process.
_GROUPS = (
    (
        "e1_paths",
        "e4_epochs",
        "e2_memory",
        "e3_noise",
        "e4_sigma0",
        "e8_stretch",
        "e1_noise_ratio",
    ),
    (
        "e1_states_m2",
        "e1_states_m1",
        "e5_base_joint",
        "e6_training",
        "e6_robot",
        "e3_readings",
        "e9_recovery",
    ),
)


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


def build_figures(result: Any, n_jobs: int = 1) -> dict[str, Figure]:
    """Every figure of the report, rendered (``n_jobs`` > 1: in that many joblib processes)."""
    if n_jobs > 1:
        from joblib import Parallel, delayed

        from ..._workers import run_in_worker

        me = os.getpid()
        parts = Parallel(n_jobs=min(n_jobs, len(_GROUPS)))(
            delayed(run_in_worker)(me, render_figures, g, result) for g in _GROUPS
        )
        pngs = {
            n: b for g, p in zip(_GROUPS, parts, strict=True) for n, b in zip(g, p, strict=True)
        }
    else:
        names = [n for g in _GROUPS for n in g]
        pngs = dict(zip(names, render_figures(names, result), strict=True))
    eight = result.eights[result.settings.figure_eight]
    return {
        name: Figure(name, pngs[name], caption.format(eight=eight), dpi)
        for name, (_, _, caption, dpi) in FIGURES.items()
    }


def write_study_report(
    out_dir,
    result: Any,
    *,
    command: str = "vqtam paper",
    timings: dict[str, float] | None = None,
    n_jobs: int = 1,
    second: tuple[int, list[Claim]] | None = None,
) -> tuple[Path, list[Claim], dict[str, float]]:
    """Evaluate the claims, draw the figures and write the report folder atomically.

    Parameters
    ----------
    out_dir : path-like
    result : StudyResult
    command : str
        The command line that reruns this study (printed in the report).
    timings : dict, optional
        Wall times (s) measured before the report (e.g. start-up, trials), shown in it.
    n_jobs : int, default=1
        Processes that draw and render the figures (joblib).
    second : (base_seed, claims), optional
        The claims of the same study on a second seed set: each verdict's stability then
        records whether that set gives the same verdict (``second_seed_set``).

    Returns
    -------
    path : Path
    claims : list of Claim
    timings : dict
        ``timings`` plus ``figures and claims`` (evaluating the claims, drawing and rendering
        the figures) and ``report (write)`` (measured after the report is written, so not in
        it).
    """
    from ..claims.stability import bootstrap_verdicts, mark_second_seed_set

    timings = dict(timings or {})
    t0 = time.perf_counter()
    claims = evaluate_claims(result)
    t_st = time.perf_counter()
    n_resamples = int(getattr(result.settings, "n_resamples", 0))
    stability = bootstrap_verdicts(result, claims, n_resamples)
    for c in claims:
        c.stability = stability[c.id].as_dict() if c.id in stability else {}
    if second is not None:
        mark_second_seed_set(claims, *second)
    timings["verdict stability"] = time.perf_counter() - t_st
    figs = build_figures(result, n_jobs)
    timings["figures and claims"] = time.perf_counter() - t0
    sections = build_sections(result, claims, figs, command=command, timings=timings)
    numbers = {
        "claims": [
            {
                "id": c.id,
                "verdict": c.verdict,
                "statement": c.statement,
                "rule": c.rule,
                "measured": c.measured,
                "details": c.details,
                "reading": c.reading,
                "protocol": c.protocol,
                "stability": c.stability,
                "numbers": c.numbers,
            }
            for c in claims
        ],
        "settings": result.settings.describe(),
        "versions": result.versions,
        "backend": result.backend,
        "timings_s": timings,
        "command": command,
    }
    t1 = time.perf_counter()
    path = write_report(
        out_dir,
        "VQTAM on the simulated PUMA 560: the paper's experiments, reproduced",
        sections,
        numbers=numbers,
    )
    timings["report (write)"] = time.perf_counter() - t1
    return path, claims, timings
