"""Every study figure is fit for a paper: no text on text, >= 150 dpi at its printed size,
variance axes that spread the small variances, readable 3-D panels.

Drawn on the tiny study's records widened to the full study's grids (the records of one
level copied to every level of the default grid: the layout depends on the grid, not on the
values), so that the crowded axes of the full run are the ones checked.
"""

import copy
import dataclasses

import numpy as np
import pytest

from vqtam.study import figure_check, figure_style
from vqtam.study.report.write import FIGURES, render_figures
from vqtam.study.settings import StudySettings


def widened(result):
    """``result`` with the full study's noise, epoch and training grids (copied records)."""
    full = StudySettings.default()
    tables = copy.deepcopy(result.tables)
    rng = np.random.default_rng(0)

    def spread(table, key, values):
        recs = tables.get(table) or []
        if not recs:
            return
        first = recs[0][key]
        model = [r for r in recs if r[key] == first]
        out = []
        for k, v in enumerate(values):
            for r in model:
                new = {**r, key: v}
                for f in ("nrmse_setpoints", "nrmse_one_step"):
                    if f in new:
                        new[f] = float(new[f]) * (1 + 0.3 * k) + 1e-3 * rng.random()
                out.append(new)
        tables[table] = out

    for t in ("E3", "E3_one_step", "E3_delay_line"):
        spread(t, "variance_deg2", full.noise_variances_deg2)
    spread("E4", "epochs", full.epochs)
    recs = []
    for name, values in full.training_grid:
        model = [r for r in tables["E6_training"] if r["parameter"] == "eta0"]
        ref = dict(full.model_params)[name]
        for v in values:
            recs += [{**r, "parameter": name, "value": v, "paper_value": ref} for r in model]
    tables["E6_training"] = recs
    settings = dataclasses.replace(
        result.settings,
        noise_variances_deg2=full.noise_variances_deg2,
        epochs=full.epochs,
        training_grid=full.training_grid,
    )
    return dataclasses.replace(result, tables=tables, settings=settings)


@pytest.fixture(scope="module")
def full_grid_study(tiny_study):
    return widened(tiny_study)


def _draw(name, result):
    import matplotlib.style

    fn, kwargs, _, dpi = FIGURES[name]
    figure_style._import_toolbox_backend()
    with matplotlib.style.context(figure_style.STYLE):
        fig = fn(result, **kwargs)
        fig.set_dpi(dpi)
        return fig, figure_check.text_overlaps(fig)


@pytest.mark.parametrize("name", list(FIGURES))
def test_no_text_overlaps_and_the_figure_prints_at_150_dpi_on_a_page(full_grid_study, name):
    import io

    fig, overlaps = _draw(name, full_grid_study)
    assert overlaps == [], f"{name}: overlapping text {overlaps[:5]}"
    width_in, height_in = fig.get_size_inches()
    assert width_in <= figure_style.PAGE_WIDTH_IN + 1e-9  # printable on a page as it is
    assert height_in <= figure_style.PAGE_HEIGHT_IN + 1e-9
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=FIGURES[name][3])  # as render_figures does
    assert figure_check.printed_dpi(buf.getvalue(), width_in) >= 150


def test_the_report_renders_its_figures_at_their_dpi(tiny_study):
    (png,) = render_figures(["e2_memory"], tiny_study)
    assert figure_check.printed_dpi(png, 7.2) == pytest.approx(figure_style.DPI, abs=1)


def test_the_overlap_check_finds_tick_labels_that_run_together():
    """The attack: the old E3 axis printed "0.00" "0.04" "0.09" on top of each other."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.0, 2.0))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    levels = StudySettings.default().noise_variances_deg2
    ax.plot(levels, np.arange(len(levels)))
    ax.set_xscale("function", functions=(np.sqrt, np.square))
    ax.set_xticks(levels, [f"{v:g}\n{np.sqrt(v) / 22.4:.2f}" for v in levels])
    assert figure_check.text_overlaps(fig)


@pytest.mark.parametrize("name", ["e3_noise", "e3_readings"])
def test_variance_axes_are_square_root_or_log(full_grid_study, name):
    fig, _ = _draw(name, full_grid_study)
    scales = {ax.get_xscale() for ax in fig.axes if ax.get_xlabel().startswith("variance")}
    assert scales and scales <= {"function", "log"}
    # 0-50 deg^2 (where the methods differ) takes at least a fifth of the axis, not 5 %
    ax = next(a for a in fig.axes if a.get_xlabel().startswith("variance"))
    to_axes = ax.transScale + ax.transLimits
    x0, x50 = (to_axes.transform([[v, 1.0]])[0, 0] for v in (0.0, 50.0))
    assert x50 - x0 >= 0.2


def test_e1_paths_panels_are_large_and_have_tick_values(full_grid_study):
    fig, _ = _draw("e1_paths", full_grid_study)
    dpi = FIGURES["e1_paths"][3]
    panels = [ax for ax in fig.axes if ax.name == "3d"]
    assert len(panels) == 8
    for ax in panels:
        width_px = ax.get_position().width * fig.get_figwidth() * dpi
        assert width_px >= 300
        labels = [t.get_text() for t in ax.xaxis.get_ticklabels() if t.get_text()]
        assert labels and all(any(c.isdigit() for c in s) for s in labels)


def test_e3_readings_caption_says_where_the_spacing_fraction_is(full_grid_study):
    """The old caption said "top" for what the figure prints on each tick's second line."""
    fig, _ = _draw("e3_readings", full_grid_study)
    caption = FIGURES["e3_readings"][2]
    labels = [t.get_text() for t in fig.axes[0].xaxis.get_ticklabels() if t.get_text()]
    assert labels and all(len(s.splitlines()) == 2 for s in labels)  # variance, then fraction
    assert "second line" in caption and "top" not in caption
    assert fig.axes[0].xaxis.get_ticks_position() == "bottom"
