"""Figures of the robot loop: the paper's Fig. 3 and an animation, headless (Agg).

Every function takes plain arrays (and optionally an :class:`~vqtam.robot.Eight` for the
desired path) and returns a :class:`matplotlib.figure.Figure` or the path it wrote, so the
paper study reuses them as they are. Figures are built on ``matplotlib.figure.Figure`` with
the Agg canvas, never through pyplot's global state, and nothing here runs inside the loop.

The arm is drawn by the toolbox's matplotlib backend (``RobotPlot`` of
``roboticstoolbox.backends.PyPlot``: the links as a polyline through ``fkine_all``, with its
shadow on the floor), pinned to the configuration asked for. Which arm: ``robot=`` (a toolbox
model or a name of :func:`vqtam.robot.plants.arms.resolve_arm`); for a log, the arm recorded in its
metadata (:func:`log_robot`); with neither, the PUMA 560 for 6 joints, and for any other
number of joints a ``ValueError`` asking for ``robot=``.

- :func:`plot_path` -- 3-D end-effector path, desired vs reproduced, numbered states, the arm.
- :func:`plot_states` -- the paper's Fig. 3: one small 3-D view per state, the arm in that
  state, the end-effector as an open circle, the state's number at the upper right.
- :func:`plot_log` -- a reproduction log: the path, and the joint angles against the steps.
- :func:`animate` -- GIF of the arm going through a joint trajectory (PIL, frame durations in
  milliseconds).
- :func:`save_figure` -- PNG (or any matplotlib format), written atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..._validation import check_array
from ..plants.joint_units import prismatic_joints, to_display
from .parts import (  # noqa: F401 - _figure: the Agg canvas, for the study's figures
    _ARM_COLOR,
    _DESIRED_COLOR,
    _REPRODUCED_COLOR,
    _VIEW,
    _arm_points,
    _desired_points,
    _figure,
    _frame_axes,
    _label_every,
    _n_joints,
    _quiet_ticks,
    _robot,
    _smooth_closed,
    draw_arm,
    log_robot,
)

__all__ = [
    "draw_arm",
    "log_robot",
    "plot_log",
    "plot_path",
    "plot_states",
    "save_figure",
]


def plot_path(
    desired: Any = None,
    reproduced=None,
    arm=None,
    *,
    robot: Any = None,
    title: str | None = None,
    number_reproduced: bool = True,
    view: tuple[float, float] = _VIEW,
    ax=None,
    figsize: tuple[float, float] = (6.0, 6.0),
):
    """3-D end-effector path, desired vs reproduced, with numbered states and the arm.

    Parameters
    ----------
    desired : Eight or array_like of shape (n, 3), optional
        The desired path (dashed, states numbered; an Eight's crossing labelled "0,4"; an
        Eight is drawn as the smooth closed path through its states).
    reproduced : array_like, shape (m, 3), optional
        Reproduced end-effector positions (e.g. ``log.ee_positions``), metres: open circles
        joined by a line, numbered 1..m (every k-th on long runs, about 12 numbers at most).
    arm : array_like, shape (n_joints,) or (k, n_joints), optional
        Configuration(s) to draw the arm in, radians; several are drawn fading in.
    robot : str or toolbox robot, optional
        Default the PUMA 560 (6 joints; other arms must be named).
    title : str, optional
    number_reproduced : bool, default=True
    view : (elevation, azimuth), degrees
    ax : a 3-D matplotlib axes, optional
        Draw into it instead of a new figure.
    figsize : (width, height), inches

    Returns
    -------
    matplotlib.figure.Figure
    """
    robot = _robot(robot, _n_joints(arm))
    if ax is None:
        fig = _figure(figsize)
        ax = fig.add_subplot(111, projection="3d", proj_type="ortho")
    fig = ax.figure
    shown: list[np.ndarray] = []
    pts, labels = _desired_points(desired)
    if pts is not None:
        curve = _smooth_closed(pts) if hasattr(desired, "points") else pts
        ax.plot(
            curve[:, 0],
            curve[:, 1],
            curve[:, 2],
            "--",
            color=_DESIRED_COLOR,
            lw=1.2,
            label="desired",
        )
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=14, color=_DESIRED_COLOR)
        for p, text in zip(pts, labels, strict=True):
            if text:
                ax.text(
                    p[0],
                    p[1],
                    p[2] + 0.015,
                    text,
                    color=_DESIRED_COLOR,
                    fontsize=9,
                    ha="center",
                    va="bottom",
                )
        shown.append(pts)
    if reproduced is not None:
        rep = np.asarray(reproduced, dtype=float).reshape(-1, 3)
        ok = np.all(np.isfinite(rep), axis=1)
        rep = rep[ok]
        if len(rep):
            ax.plot(
                rep[:, 0], rep[:, 1], rep[:, 2], "-", color=_REPRODUCED_COLOR, lw=1.0, alpha=0.8
            )
            ax.scatter(
                rep[:, 0],
                rep[:, 1],
                rep[:, 2],
                s=36,
                facecolors="none",
                edgecolors=_REPRODUCED_COLOR,
                label="reproduced",
            )
            if number_reproduced:
                every = _label_every(len(rep))
                for k, p in enumerate(rep, start=1):
                    if (k - 1) % every and k != len(rep):
                        continue
                    ax.text(
                        p[0],
                        p[1],
                        p[2] - 0.03,
                        str(k),
                        color=_REPRODUCED_COLOR,
                        fontsize=7,
                        ha="center",
                        va="top",
                    )
            shown.append(rep)
    if arm is not None:
        qs = np.atleast_2d(np.asarray(arm, dtype=float))
        for i, q in enumerate(qs):
            alpha = 0.25 + 0.75 * (i + 1) / len(qs)
            plot = draw_arm(ax, q, robot, linewidth=4.0 if i == len(qs) - 1 else 2.0)
            for line in plot.links:
                line.set_alpha(alpha)
            shown.append(_arm_points(q, robot))
    _frame_axes(ax, shown, robot, view)
    if ax.get_legend_handles_labels()[1]:  # a run with no reproduced point has no label
        ax.legend(loc="upper left", fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def plot_states(
    joints,
    *,
    desired: Any = None,
    robot: Any = None,
    ncols: int = 3,
    title: str | None = None,
    view: tuple[float, float] = _VIEW,
    panel_size: float = 3.4,
):
    """The paper's Fig. 3: the arm in each state, the state's number at the upper right.

    Parameters
    ----------
    joints : array_like, shape (n_states, n_joints)
        The states to show, radians (e.g. the measured states of a reproduction, with the
        start first).
    desired : Eight or array_like of shape (n, 3), optional
        Drawn faintly in every panel.
    robot : str or toolbox robot, optional
        Default the PUMA 560 (6 joints; other arms must be named).
    ncols : int, default=3
    title : str, optional
    view : (elevation, azimuth), degrees
    panel_size : float, default=3.4
        Inches per panel (3.4 in at the report's 110 dpi: the 3-D axes about 250 px wide,
        enough to see the arm and the eight).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..plants.kinematics import ee_positions

    q = check_array(joints, "joints", ndim=2)
    robot = _robot(robot, q.shape[1])
    n = len(q)
    ncols = max(1, min(int(ncols), n))
    nrows = -(-n // ncols)
    fig = _figure((panel_size * ncols, panel_size * nrows + (0.3 if title else 0.0)))
    pts, _ = _desired_points(desired)
    curve = None if pts is None else _smooth_closed(pts) if hasattr(desired, "points") else pts
    ee = ee_positions(q, robot)
    everything = [ee] + ([pts] if pts is not None else []) + [_arm_points(qk, robot) for qk in q]
    for k in range(n):
        ax = fig.add_subplot(nrows, ncols, k + 1, projection="3d", proj_type="ortho")
        if curve is not None:
            ax.plot(curve[:, 0], curve[:, 1], curve[:, 2], "--", color="0.45", lw=1.1)
        ax.plot(
            ee[: k + 1, 0], ee[: k + 1, 1], ee[: k + 1, 2], "-", color=_REPRODUCED_COLOR, lw=0.8
        )
        draw_arm(ax, q[k], robot, linewidth=3.0)
        ax.scatter(
            [ee[k, 0]],
            [ee[k, 1]],
            [ee[k, 2]],
            s=40,
            facecolors="none",
            edgecolors="k",
            linewidths=1.2,
            zorder=10,
        )
        _frame_axes(ax, everything, robot, view)
        ax.set_xticklabels([])
        ax.set_yticklabels([])
        ax.set_zticklabels([])
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_zlabel("")
        ax.text2D(
            0.95,
            0.92,
            str(k),
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=12,
            fontweight="bold",
        )
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def plot_log(log: Any, eight: Any = None, *, robot: Any = None, title: str | None = None):
    """A reproduction log: 3-D path (desired vs reproduced, the arm at the last state) and the
    joint values against the step (revolute in degrees; prismatic in mm, on a right-hand axis),
    with the stop reason.

    Parameters
    ----------
    log : ReproductionLog
    eight : Eight, optional
        The desired trajectory (path and joint angles; the reproduction is assumed to start
        at its state 0).
    robot : str or toolbox robot, optional
        Default the arm in the log's metadata (:func:`log_robot`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    robot = log_robot(log, robot)
    fig = _figure((12.0, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d", proj_type="ortho")
    traj = log.trajectory(include_start=True)
    arm = traj[-1] if len(traj) else None
    plot_path(eight, log.ee_positions, arm, robot=robot, ax=ax3)
    ax = fig.add_subplot(1, 2, 2)
    steps = np.arange(log.n_steps + 1)
    colors = [f"C{j}" for j in range(log.n_joints)]
    pris = log_prismatic(log, robot)
    # revolute joints in degrees on the left axis, prismatic ones in mm on a right one
    ax_mm = ax.twinx() if pris.any() else None
    axes = [ax_mm if p else ax for p in pris]
    traj_d = to_display(np.asarray(traj).reshape(-1, log.n_joints), pris)
    if eight is not None and log.n_steps:
        des = to_display(np.vstack([eight.cycle[:1], eight.desired(log.n_steps)]), pris)
        for j in range(log.n_joints):
            axes[j].plot(steps, des[:, j], "o", mfc="none", color=colors[j], ms=7, alpha=0.6)
    sp = to_display(log.setpoints, pris) if log.n_steps else None
    for j in range(log.n_joints):
        label = f"joint {j + 1}" + (" (mm)" if pris[j] else "")
        axes[j].plot(steps, traj_d[:, j], "-", color=colors[j], lw=1.2, label=label)
        if sp is not None:
            axes[j].plot(steps[1:], sp[:, j], "x", color=colors[j], ms=5)
    ax.set_xlabel("step")
    ax.set_ylabel("joint angle (deg)" if not pris.all() else "")
    handles, labels = ax.get_legend_handles_labels()
    if ax_mm is not None:
        ax_mm.set_ylabel("prismatic joint (mm)")
        more = ax_mm.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    # beside the axes, never on the traces (7 joints fill the whole range of angles)
    ax.legend(
        handles,
        labels,
        fontsize=8,
        loc="upper left",
        bbox_to_anchor=(1.08 if ax_mm is not None else 1.01, 1.0),
        frameon=False,
    )
    ax.set_title(
        "lines: measured, x: setpoints"
        + (", o: desired" if eight is not None else "")
        + f"\nstop: {log.stop_reason} at step {log.stop_step}",
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def log_prismatic(log: Any, robot: Any = None) -> np.ndarray:
    """Which joints of a log are prismatic (bool, n_joints): its meta's ``joint_units``
    (``"m"``), else its arm's (:func:`~vqtam.robot.plants.joint_units.prismatic_joints`)."""
    units = log.meta.get("joint_units") if isinstance(log.meta, dict) else None
    if isinstance(units, list) and len(units) == log.n_joints:
        return np.array([u == "m" for u in units])
    return prismatic_joints(robot, log.n_joints)


def save_figure(fig, path, dpi: float = 120.0) -> Path:
    """Write ``fig`` atomically (format from the suffix, e.g. .png). Returns the path."""
    from ...io import atomic_open

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=dpi)
    return path
