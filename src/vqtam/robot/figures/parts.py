"""The building blocks of the robot figures: the Agg figure, the arm to draw, the axes.

Shared by :mod:`vqtam.robot.figures.states` (the paths, the paper's Fig. 3, the log) and
:mod:`vqtam.robot.figures.animation` (the GIF). :func:`log_robot` and :func:`draw_arm` are public
(re-exported by :mod:`vqtam.robot.figures.states`); the rest is theirs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import check_array

__all__ = ["ArmPlot", "draw_arm", "log_robot"]

_ARM_COLOR = "#E16F6D"
_DESIRED_COLOR = "0.25"
_REPRODUCED_COLOR = "#1f77b4"
_VIEW = (22.0, -50.0)  # elevation, azimuth (degrees, matplotlib's view_init)


def _figure(figsize: tuple[float, float]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _robot(robot: Any, n_joints: int | None = None) -> Any:
    """The toolbox model to draw: ``robot`` (name or model), else the PUMA for 6 joints."""
    from ..plants.arms import resolve_arm

    if robot is not None:
        model = resolve_arm(robot)
        if n_joints is not None and model.n != n_joints:
            raise ValueError(
                f"robot {getattr(model, 'name', model)!r} has {model.n} joints, the "
                f"configurations to draw have {n_joints}"
            )
        return model
    if n_joints not in (None, 6):
        raise ValueError(
            f"the configurations have {n_joints} joints: pass robot= (a roboticstoolbox model "
            "or a name such as 'Panda'); only 6 joints default to the PUMA 560"
        )
    return resolve_arm("Puma560")


def _n_joints(q) -> int | None:
    if q is None:
        return None
    shape = np.shape(q)
    return int(shape[-1]) if len(shape) else None


def log_robot(log: Any, robot: Any = None) -> Any:
    """The arm a reproduction log was run on: ``robot`` if given, else the name in
    ``log.meta["robot"]``, else the PUMA 560 for a 6-joint log.

    Raises
    ------
    ValueError
        The log names an arm that cannot be rebuilt (a model passed as an object), or has
        no name and not 6 joints; pass ``robot``.
    """
    if robot is not None:
        return _robot(robot, log.n_joints)
    meta = log.meta if isinstance(log.meta, dict) else {}
    if meta.get("robot_file"):
        return _file_robot(meta, log.n_joints)
    name = meta.get("robot")
    if name is None:
        return _robot(None, log.n_joints)
    try:
        return _robot(str(name), log.n_joints)
    except ValueError as exc:
        raise ValueError(
            f"the log's arm {name!r} cannot be drawn ({exc}); pass robot= (--robot NAME)"
        ) from None


class ArmPlot:
    """The toolbox's ``RobotPlot`` of an arm, drawn on to the tool point.

    The toolbox draws the link frames of ``fkine_all``, which stop at the last link frame;
    a model with a tool transform (the Panda's hand, 0.103 m) has its end effector beyond
    it. This adds that last segment (and its shadow), so that every arm is drawn to the
    point ``fkine`` reports. Set :attr:`q` and call :meth:`draw` to move it.

    Attributes
    ----------
    plot : roboticstoolbox RobotPlot
    links : list of matplotlib Line3D
        The toolbox's link lines, then the tool segment (if the model has a tool offset).
    """

    def __init__(self, plot: Any, robot: Any, color: str, linewidth: float) -> None:
        from ..plants.kinematics import _has_tool

        self.plot, self.robot = plot, robot
        self.hand = self.hand_shadow = None
        if _has_tool(robot):
            ax = plot.env.ax
            (self.hand,) = ax.plot([], [], [], color=color, linewidth=linewidth)
            if plot.shadow:
                (self.hand_shadow,) = ax.plot([], [], [], color="0.8", linewidth=2)

    @property
    def q(self) -> np.ndarray:
        return self.plot.q

    @q.setter
    def q(self, q) -> None:
        self.plot.q = q

    @property
    def links(self) -> list:
        return list(self.plot.links) + ([self.hand] if self.hand is not None else [])

    def draw(self) -> None:
        """Draw the links at :attr:`q`, then the segment from the last frame to the tool."""
        self.plot.draw()
        if self.hand is None:
            return
        q = np.asarray(self.plot.q, dtype=float)
        last = np.asarray(self.robot.fkine_all(q)[-1].t, dtype=float)
        tool = np.asarray(self.robot.fkine(q).t, dtype=float)
        seg = np.vstack([last, tool])
        self.hand.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
        if self.hand_shadow is not None:
            self.hand_shadow.set_data_3d(seg[:, 0], seg[:, 1], np.zeros(2))


def _file_robot(meta: dict, n_joints: int) -> Any:
    """The toolbox model of the URDF or MJCF file a log was run on (``meta["robot_file"]``)."""
    from pathlib import Path

    path = Path(str(meta["robot_file"]))
    if not path.is_file():
        raise ValueError(f"the log's arm file {path} does not exist; pass robot= (--robot NAME)")
    from ..plants.mujoco.file_robot import file_robot

    try:
        robot = file_robot(path, meta.get("package_path") or ())
    except ValueError as exc:  # an MJCF that is no serial chain of hinges
        raise ValueError(f"{exc}; pass robot= (--robot NAME) to draw another arm") from None
    if robot.n != n_joints:
        raise ValueError(f"the log has {n_joints} joints but {path.name} has {robot.n}")
    return robot


def draw_arm(
    ax, q, robot: Any = None, color: str = _ARM_COLOR, linewidth: float = 4.0, shadow: bool = True
) -> ArmPlot:
    """Draw the arm at ``q`` (n_joints,) radians into a 3-D axes with the toolbox's backend,
    on to the tool point of ``fkine`` (the Panda's hand included).

    Returns an :class:`ArmPlot` (set ``.q`` and call ``.draw()`` to move it).
    """
    from roboticstoolbox.backends.PyPlot import PyPlot
    from roboticstoolbox.backends.PyPlot.RobotPlot import RobotPlot

    model = _robot(robot, _n_joints(q))
    env = PyPlot()  # a scene without a window: only its axes are used
    env.ax, env.fig, env.limits = ax, ax.figure, None
    plot = RobotPlot(
        model,
        env,
        readonly=True,
        display=True,
        jointaxes=False,
        jointlabels=False,
        eeframe=False,
        shadow=shadow,
        name=False,
        options={
            "robot": {"color": color, "linewidth": linewidth},
            "shadow": {"color": "0.8", "linewidth": 2},
        },
        q=np.asarray(q, dtype=float),
    )
    arm = ArmPlot(plot, model, color, linewidth)
    arm.draw()
    return arm


def _desired_points(desired: Any) -> tuple[np.ndarray | None, list[str]]:
    """(points (n, 3), labels) of a desired path given as an Eight or an array."""
    if desired is None:
        return None, []
    pts = getattr(desired, "points", None)
    if pts is not None:  # an Eight: one label per distinct place
        labels = [str(k) for k in range(len(pts) - 1)]
        c0, c1 = desired.crossing
        labels[c0] = f"{c0},{c1}"
        labels[c1] = ""
        return np.asarray(pts, dtype=float), [*labels, ""]
    pts = check_array(desired, "desired", ndim=2, n_cols=3)
    return pts, [str(k) for k in range(len(pts))]


def _smooth_closed(points: np.ndarray, n: int = 240) -> np.ndarray:
    """The smooth closed path through ``points`` (n_states, 3), first == last: a periodic
    cubic spline on the chord length, so a 9-state eight is drawn as an eight, not as the
    straight segments between its states (a bow-tie)."""
    from scipy.interpolate import CubicSpline

    pts = np.asarray(points, dtype=float)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.concatenate([[True], steps > 1e-12])  # drop repeated consecutive states
    pts, steps = pts[keep], steps[steps > 1e-12]
    if len(pts) < 4 or not np.allclose(pts[0], pts[-1]):
        return pts
    u = np.concatenate([[0.0], np.cumsum(np.sqrt(steps))])  # centripetal: no overshoot loops
    spline = CubicSpline(u, pts, bc_type="periodic")
    return spline(np.linspace(0.0, u[-1], n))


def _label_every(n: int, most: int = 12) -> int:
    """Number every k-th of ``n`` points so that at most about ``most`` labels are drawn."""
    return max(1, -(-n // most))


def _quiet_ticks(ax) -> None:
    """Three ticks per 3-D axis, small labels, so that neighbouring labels never collide."""
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(3))
        axis.set_tick_params(labelsize=7, pad=0)
        axis.label.set_size(8)


def _frame_axes(ax, points: list[np.ndarray], robot: Any, view: tuple[float, float]) -> None:
    """Equal-scale limits around the points and the robot's base, floor at z = 0."""
    pts = np.vstack([p for p in points if p is not None and len(p)] + [np.zeros((1, 3))])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, 0.3) * 1.08
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(0.0, centre[2] - half), max(0.0, centre[2] - half) + 2 * half)
    ax.set_box_aspect((1.0, 1.0, 1.0), zoom=0.9)
    ax.view_init(elev=view[0], azim=view[1])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    _quiet_ticks(ax)


def _arm_points(q: np.ndarray, robot: Any) -> np.ndarray:
    """The frame origins, then the tool point: what :func:`draw_arm` draws."""
    from ..plants.kinematics import ee_positions, frame_origins

    return np.vstack([frame_origins(q, robot), ee_positions(q, robot)[None, :]])
