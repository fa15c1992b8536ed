"""Figures: the 3-D path with numbered states and the arm, Fig. 3 panels, the log, a GIF."""

import numpy as np
import pytest

from vqtam.robot import ReproductionLog, figure_eights, frame_origins
from vqtam.robot.figures import states as F
from vqtam.robot.figures.animation import _animation_figure, animate

EIGHT = figure_eights()[3]


def texts(ax):
    return [t.get_text() for t in ax.texts]


def test_path_figure_numbers_the_states_and_draws_the_arm_where_fk_says():
    from matplotlib.figure import Figure

    reproduced = EIGHT.points[1:] + 0.005
    fig = F.plot_path(EIGHT, reproduced, EIGHT.joints[2], title="memory 2")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    labels = texts(ax)
    assert "0,4" in labels and {"1", "2", "3", "5", "6", "7"} <= set(labels)
    assert {str(k) for k in range(1, 9)} <= set(labels)  # the reproduced steps
    # the arm: the toolbox's RobotPlot line runs through the link frames of the state
    origins = frame_origins(EIGHT.joints[2])
    arm_lines = [ln for ln in ax.lines if np.asarray(ln.get_data_3d()).shape[1] == len(origins)]
    assert any(np.allclose(np.asarray(ln.get_data_3d()).T, origins) for ln in arm_lines)


def test_states_figure_is_the_papers_fig3():
    fig = F.plot_states(EIGHT.joints, desired=EIGHT, ncols=5, title="Fig. 3a")
    assert len(fig.axes) == 9
    for k, ax in enumerate(fig.axes):
        assert str(k) in texts(ax)  # the number at the upper right


def test_log_figure_with_and_without_steps(tmp_path):
    nan = np.full(6, np.nan)
    empty = ReproductionLog(
        np.zeros((0, 6)),
        np.zeros((0, 6)),
        *(np.zeros(0) for _ in range(5)),
        np.zeros((0, 3)),
        EIGHT.joints[[7, 0]],
        "collision",
        "at the start",
        0,
        nan,
        nan,
        nan,
    )
    from vqtam.robot import ee_positions

    q = EIGHT.joints[1:]
    full = ReproductionLog(
        q,
        q,
        np.arange(8.0),
        *(np.full(8, 1e-5) for _ in range(4)),
        ee_positions(q),
        EIGHT.joints[[7, 0]],
        "completed",
        "all 8 steps",
        8,
        nan,
        nan,
        nan,
    )
    for log in (empty, full):
        fig = F.plot_log(log, EIGHT)
        assert len(fig.axes) == 2
        path = F.save_figure(fig, tmp_path / "log.png")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_gif_has_one_frame_per_state_and_ms_durations(tmp_path):
    from PIL import Image

    path = animate(
        EIGHT.joints, tmp_path / "eight.gif", desired=EIGHT, fps=5, dpi=40, figsize=(3, 3)
    )
    with Image.open(path) as im:
        assert im.n_frames == 9
        assert im.info["duration"] == 200  # milliseconds, as PIL expects
        assert im.info["loop"] == 0


def test_bad_input():
    with pytest.raises(ValueError, match="desired must have 3 columns"):
        F.plot_path(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="fps"):
        animate(EIGHT.joints, "x.gif", fps=0)


def test_the_desired_eight_is_drawn_smooth_through_its_states():
    curve = F._smooth_closed(EIGHT.points)
    assert len(curve) > 100 and np.allclose(curve[0], curve[-1])
    # it passes through every state (the spline's knots) ...
    gaps = [np.min(np.linalg.norm(curve - p, axis=1)) for p in EIGHT.points]
    assert max(gaps) < 0.01
    # ... and is not the bow-tie of straight segments: a midpoint between two states lies off
    # the chord
    chord_mid = (EIGHT.points[1] + EIGHT.points[2]) / 2
    assert np.min(np.linalg.norm(curve - chord_mid, axis=1)) > 1e-3
    open_path = np.cumsum(np.ones((5, 3)), axis=0)  # not closed: drawn as given
    assert np.array_equal(F._smooth_closed(open_path), open_path)


@pytest.mark.parametrize(("n", "most_labels"), [(8, 8), (12, 12), (13, 8), (200, 13), (401, 14)])
def test_step_numbers_are_thinned_on_long_runs(n, most_labels):
    t = np.linspace(0, 2 * np.pi, n)
    rep = np.column_stack([0.5 + 0.1 * np.sin(t), 0.1 * np.cos(t), 0.5 + 0 * t])
    fig = F.plot_path(None, rep, None)
    numbers = [s for s in texts(fig.axes[0]) if s.isdigit()]
    assert len(numbers) <= most_labels and str(n) in numbers and "1" in numbers


def test_3d_axes_have_few_ticks_so_labels_do_not_collide():
    fig = F.plot_path(EIGHT, None, EIGHT.joints[0])
    ax = fig.axes[0]
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        lo, hi = sorted(axis.get_view_interval())
        ticks = [t for t in axis.get_major_locator()() if lo <= t <= hi]
        assert 2 <= len(ticks) <= 4


def test_gif_legend_names_every_line():
    fig, _, _ = _animation_figure(EIGHT.joints[:2], EIGHT, None, None, (22.0, -50.0), (5, 5))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["desired", "end-effector", "arm (measured joints)"]
    fig, _, _ = _animation_figure(EIGHT.joints[:2], None, None, None, (22.0, -50.0), (5, 5))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["end-effector", "arm (measured joints)"]


def test_figures_draw_any_arm_and_ask_for_it_beyond_six_joints(tmp_path):
    from vqtam.robot import place_eight

    eight = place_eight("Panda", "vertical_gerono")
    with pytest.raises(ValueError, match="7 joints: pass robot="):
        F.plot_path(eight, None, eight.joints[0])
    with pytest.raises(ValueError, match="has 6 joints, the configurations to draw have 7"):
        F.plot_path(eight, None, eight.joints[0], robot="UR5")
    fig = F.plot_path(eight, None, eight.joints[:3], robot="Panda")
    F.save_figure(fig, tmp_path / "panda.png")
    assert (tmp_path / "panda.png").stat().st_size > 1000
    fig = F.plot_states(eight.joints[:2], desired=eight, robot="Panda")
    assert len(fig.axes) == 2


@pytest.mark.parametrize("name", ["Panda", "UR5", "Puma560"])
def test_every_arm_is_drawn_to_its_tool_point(name):
    """The drawn arm ends where fkine puts the tool (the Panda's hand is 0.103 m beyond its
    last link frame, which the toolbox's own plot stops at), and moves with it."""
    from matplotlib.figure import Figure

    from vqtam.robot.plants.arms import resolve_arm

    robot = resolve_arm(name)
    rng = np.random.default_rng(1)
    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    for k in range(2):
        q = robot.qr if hasattr(robot, "qr") and k == 0 else rng.uniform(-1, 1, robot.n)
        if k == 0:
            arm = F.draw_arm(ax, q, robot)
        else:
            arm.q = q
            arm.draw()
        ends = [np.asarray(ln.get_data_3d())[:, -1] for ln in arm.links]
        tool = np.asarray(robot.fkine(q).t)
        assert np.allclose(ends[-1], tool, atol=1e-9), (name, ends[-1], tool)


def test_run_plot_legend_is_beside_the_joint_traces():
    """The joint legend lies outside the axes that hold the traces (the Panda's 7 joints and
    the UR5's 6 fill the whole range of angles: inside, the legend covered some)."""
    from vqtam.robot import ee_positions

    nan = np.full(6, np.nan)
    q = EIGHT.joints[1:]
    log = ReproductionLog(
        q, q, np.arange(8.0), *(np.full(8, 1e-5) for _ in range(4)), ee_positions(q),
        EIGHT.joints[[7, 0]], "completed", "all 8 steps", 8, nan, nan, nan,
    )  # fmt: skip
    fig = F.plot_log(log, EIGHT)
    fig.canvas.draw()
    ax = fig.axes[-1]
    assert ax.get_legend().get_window_extent().x0 >= ax.get_window_extent().x1
