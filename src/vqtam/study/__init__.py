"""The paper study: every experiment of Barreto & Araujo's VQTAM paper on the simulated PUMA.

``vqtam paper`` (:mod:`vqtam.cli.study`) runs it and writes the report. In Python:

>>> from vqtam.study import StudySettings, run_study, write_study_report
>>> result = run_study(StudySettings.quick(), n_jobs=2, progress=True)   # doctest: +SKIP
>>> path, claims, _ = write_study_report("report", result)               # doctest: +SKIP
>>> [(c.id, c.verdict) for c in claims]                                  # doctest: +SKIP

=========================  ==================================================================
:class:`StudySettings`     every grid, seed count and plant setting (default, quick, tiny)
:func:`run_study`          run the trials (serial, joblib, Dask) -> :class:`StudyResult`
:func:`evaluate_claims`    the paper's claims with measured figures and computed verdicts
:func:`write_study_report` figures, tables, claims -> report.html / report.md / PNG / CSV / JSON
:mod:`.protocol`           teach, train, reproduce in closed loop, measure; seeds
:mod:`.experiments`        E1-E7, one (eight, seed) per trial
:mod:`.sweep`              :class:`Task`, :func:`run_trials`
:mod:`.stats`              mean and Student-t 95 % CI, paired differences
=========================  ==================================================================
"""

from .._extras import require as _require

# first: one line with the pip command when the extra is missing, before any of its imports
_require("study", "vqtam.study")

from .._moved import install as _install_moved  # noqa: E402
from .claims import VERDICTS, Claim, evaluate_claims  # noqa: E402
from .report.write import write_study_report  # noqa: E402
from .runner.run import StudyResult, run_study  # noqa: E402
from .runner.sweep import Task, run_trials  # noqa: E402
from .settings import PAPER_MODEL, RobotCondition, StudySettings  # noqa: E402

# the flat layout's module names, answered by the modules at their new places
_install_moved(
    "vqtam.study",
    {
        "e8_paths": "experiments.e8_paths",
        "e8_stretch": "experiments.e8_stretch",
        "e9_recovery": "experiments.e9_recovery",
        "_extra": "experiments._extra",
        "e1_noise_ratio": "experiments.e1_noise_ratio",
        "cth_rule": "experiments.cth_rule",
        "protocol": "runner.protocol",
        "protocol_measure": "runner.protocol_measure",
        "protocol_noise": "runner.protocol_noise",
        "sweep": "runner.sweep",
        "run": "runner.run",
        "budget": "runner.budget",
        "precompile": "runner.precompile",
        "report_beyond": "report.beyond",
        "report_paper": "report.paper",
        "report_tables": "report.tables",
        "summary": "report.summary",
        "figures": "report.figures",
        "figures_beyond": "report.figures_beyond",
        "figures_readings": "report.figures_readings",
        "figure_style": "report.figure_style",
        "figure_check": "report.figure_check",
        "figures_paths": "report.figures_paths",
        "docs_blocks": "report.docs_blocks",
    },
)

__all__ = [
    "PAPER_MODEL",
    "VERDICTS",
    "Claim",
    "RobotCondition",
    "StudyResult",
    "StudySettings",
    "Task",
    "evaluate_claims",
    "run_study",
    "run_trials",
    "write_study_report",
]
