"""An animation of the arm going through a joint trajectory: a GIF written with PIL.

:func:`animate` (re-exported by :mod:`vqtam.robot.figures.states`) draws the path figure of
:func:`~vqtam.robot.figures.states.plot_path` once and moves the arm and the end-effector trace
over
it, frame by frame (frame durations in milliseconds; the toolbox's own GIF writer passes
seconds).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..._validation import check_array, check_real
from .parts import (
    _ARM_COLOR,
    _REPRODUCED_COLOR,
    _VIEW,
    _arm_points,
    _desired_points,
    _frame_axes,
    _robot,
    draw_arm,
)

__all__ = ["animate"]


def _animation_figure(q, desired, robot, title, view, figsize):
    """(figure, the arm's RobotPlot, the end-effector trace line) of an animation, with a
    legend naming every line: desired (when given), end-effector, arm."""
    from ..plants.kinematics import ee_positions
    from .states import plot_path

    robot = _robot(robot)
    fig = plot_path(desired, None, None, robot=robot, title=title, view=view, figsize=figsize)
    ax = fig.axes[0]
    ee = ee_positions(q, robot)
    _frame_axes(
        ax, [ee, _desired_points(desired)[0]] + [_arm_points(qk, robot) for qk in q], robot, view
    )
    plot = draw_arm(ax, q[0], robot)
    (trace,) = ax.plot([], [], [], "-", color=_REPRODUCED_COLOR, lw=1.5, label="end-effector")
    ax.plot([], [], [], "-", color=_ARM_COLOR, lw=4.0, label="arm (measured joints)")
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    return fig, plot, trace


def animate(
    joints,
    path,
    *,
    desired: Any = None,
    robot: Any = None,
    fps: float = 4.0,
    dpi: float = 72.0,
    title: str | None = None,
    view: tuple[float, float] = _VIEW,
    figsize: tuple[float, float] = (5.0, 5.0),
) -> Path:
    """Write a GIF of the arm going through ``joints``, the end-effector trace growing.

    Parameters
    ----------
    joints : array_like, shape (n_frames, n_joints)
        Radians, one frame per row.
    path : path-like
        The .gif to write (atomically).
    desired : Eight or array_like of shape (n, 3), optional
        Drawn as a dashed path with numbered states.
    fps : float, default=4
        Frames per second (each frame lasts round(1000 / fps) ms; PIL takes milliseconds).
    dpi : float, default=72

    Returns
    -------
    Path
    """
    from PIL import Image

    from ...io import atomic_open
    from ..plants.kinematics import ee_positions

    q = check_array(joints, "joints", ndim=2)
    fps = check_real(fps, "fps", low=0.0, low_open=True)
    robot = _robot(robot, q.shape[1])
    fig, plot, trace = _animation_figure(q, desired, robot, title, view, figsize)
    fig.set_dpi(dpi)
    ee = ee_positions(q, robot)
    frames = []
    for k in range(len(q)):
        plot.q = q[k]
        plot.draw()
        trace.set_data_3d(ee[: k + 1, 0], ee[: k + 1, 1], ee[: k + 1, 2])
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba())
        frames.append(
            Image.fromarray(buf[..., :3].copy()).convert(
                "P", palette=Image.Palette.ADAPTIVE, colors=128
            )
        )
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        frames[0].save(
            fh,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=max(10, round(1000.0 / fps)),
            loop=0,
            disposal=2,
        )
    return path
