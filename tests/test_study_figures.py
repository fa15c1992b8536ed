"""Every figure of the study draws from the tiny study's results and renders."""

import io

import pytest

from vqtam.study import figures


@pytest.mark.parametrize(
    "name", ["e2_memory", "e3_noise", "e4_epochs", "e5_base_joint", "e6_robot", "e6_training"]
)
def test_2d_figures(tiny_study, name):
    fig = getattr(figures, name)(tiny_study)
    assert fig.axes and all(ax.has_data() for ax in fig.axes)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    assert buf.getvalue().startswith(b"\x89PNG")


def test_e1_figures_show_memory_1_and_2(tiny_study):
    fig = figures.e1_paths(tiny_study)
    assert len(fig.axes) == 8  # 4 eights (rows) x 2 memories (columns)
    assert "memory 1" in fig.axes[1].get_title() and "memory 2" in fig.axes[0].get_title()
    states = figures.e1_states(tiny_study, 1)
    assert len(states.axes) == 9  # the start and 8 steps, as the paper's Fig. 3


def test_log_axes_have_readable_ticks_at_the_data_and_close_values_are_not_both_labelled():
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.plot([0.1, 0.45, 0.9, 1.0], [1, 2, 3, 4])
    ax.set_xscale("log")
    figures._log_ticks(ax, [0.1, 0.45, 0.9, 1.0])
    assert list(ax.xaxis.get_major_locator()()) == [0.1, 0.45, 0.9]  # 1.0 is 0.05 decades on
    assert [ax.xaxis.get_major_formatter()(v) for v in (0.1, 0.9)] == ["0.1", "0.9"]


def test_a_joint_that_does_not_move_is_marked_not_plotted_as_signal(tiny_study):
    fig = figures.e5_base_joint(tiny_study)
    notes = [t.get_text() for ax in fig.axes for t in ax.texts]
    still = [e for e in tiny_study.eights if e == "sagittal_gerono"]
    assert len([n for n in notes if "does not move" in n]) == len(still) * len(
        tiny_study.settings.e5_epochs
    )
    assert fig.legends and not any(ax.get_legend() for ax in fig.axes)  # legend off the data


def test_fig3_panels_are_large_enough_to_see_the_arm(tiny_study):
    from vqtam.study.report.figure_style import DPI

    fig = figures.e1_states(tiny_study, 2)
    width_in = fig.axes[0].get_position().width * fig.get_figwidth()
    assert width_in >= 1.6  # printed, three panels across a 7.2 in page
    assert width_in * DPI >= 240  # in the report, shown 1:1
