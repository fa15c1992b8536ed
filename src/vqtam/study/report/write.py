"""The paper-study report: headline, protocol, E1-E7, the claims with their rules, the limits.

:func:`write_study_report` turns a :class:`~vqtam.study.runner.run.StudyResult` into a report
folder
through the generic writer :func:`vqtam.report.write_report` (self-contained HTML, Markdown,
PNG figures, CSV tables, numbers.json; written atomically). Everything shown is computed from
the result: the verdicts by :func:`vqtam.study.claims.evaluate_claims`, their stability and
the figures by :mod:`vqtam.study.report.render` (on the study's workers when it has them).
"""

from __future__ import annotations

import copy
import time
from pathlib import Path
from typing import Any

from ...report import Figure, Section, write_report
from ..claims import Claim, evaluate_claims
from ..runner import budget
from . import beyond as B
from . import paper as P
from .render import (
    FIGURES,
    FIGURES_ROW,
    STABILITY_ROW,
    build_figures,
    figures_and_stability,
    render_figures,
)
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


#: The part of the timings table that bootstraps the verdicts and draws the figures.
_STABILITY_FIGURES = "verdict stability and figures"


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
        Processes that draw and render the figures and run the bootstrap (joblib).
    second : (base_seed, claims), optional
        The claims of the same study on a second seed set: each verdict's stability then
        records whether that set gives the same verdict (``second_seed_set``).

    Returns
    -------
    path : Path
    claims : list of Claim
    timings : dict
        ``timings`` plus ``claims`` (evaluating them), ``verdict stability and figures``
        (the bootstrap, drawing and rendering the figures: with ``n_jobs`` > 1 one round of
        tasks on the workers, :func:`vqtam.study.report.render.figures_and_stability`; the
        same names whatever ``n_jobs``, each part's CPU time is in the budget table) and
        ``report (write)`` (measured after the report is written, so not in it).
    """
    from ..claims.stability import bootstrap_verdicts, mark_second_seed_set

    timings = dict(timings or {})
    t0 = time.perf_counter()
    claims = evaluate_claims(result)
    observed = {c.id: c.verdict for c in claims}
    n_resamples = int(getattr(result.settings, "n_resamples", 0))
    if n_jobs > 1:
        # the figures and the bootstrap's parts, one round of tasks on the workers
        t_w = time.perf_counter()
        timings["claims"] = t_w - t0
        figs, tally, records = figures_and_stability(result, observed, n_resamples, n_jobs)
        stability = tally.stabilities(observed)
        timings[_STABILITY_FIGURES] = time.perf_counter() - t_w
    else:
        t_st = time.perf_counter()
        timings["claims"] = t_st - t0
        laps = budget.Laps()
        stability = bootstrap_verdicts(result, claims, n_resamples)
        laps.lap(STABILITY_ROW)
        figs = build_figures(result, n_jobs)
        laps.lap(FIGURES_ROW)
        timings[_STABILITY_FIGURES] = time.perf_counter() - t_st
        records = laps.records({"trial": "report (this process)"})
    result = copy.copy(result)  # the report's budget table also shows its own work
    result.tables = {**result.tables, "budget": [*result.tables.get("budget", []), *records]}
    for c in claims:
        c.stability = stability[c.id].as_dict() if c.id in stability else {}
    if second is not None:
        mark_second_seed_set(claims, *second)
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
