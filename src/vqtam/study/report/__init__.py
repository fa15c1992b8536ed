"""The study's report: tables, figures and text, written as HTML, Markdown, PNG, CSV and JSON.

=========================  ======================================================================
:mod:`.write`              :func:`write_study_report`: the sections in order, the figures, the
files
:mod:`.render`             the figures (:data:`FIGURES`) and the verdicts' bootstrap as tasks on
                           the study's workers, after the trials
:mod:`.paper`              the sections on the paper's own experiments (E1-E5, Figs. 3-5)
:mod:`.beyond`             the sections beyond the paper (E6-E9), the claims, limits, settings
:mod:`.tables`             the context every section reads, and its tables
:mod:`.summary`            mean and 95 % CI over seeds, in degrees (the display edge)
:mod:`.figures`            the paper's figures; :mod:`.figures_readings` E3's readings and E4's
                           widths; :mod:`.figures_beyond` E8 and E9; :mod:`.figure_style` their
                           look
=========================  ======================================================================
"""

from .write import (
    FIGURES,
    build_figures,
    build_sections,
    headline_rows,
    raw_tables,
    render_figures,
    write_study_report,
)

__all__ = [
    "FIGURES",
    "build_figures",
    "build_sections",
    "headline_rows",
    "raw_tables",
    "render_figures",
    "write_study_report",
]
