"""Figures of the robot loop: the paper's Fig. 3, paths, logs and an animation, headless (Agg).

=========================  ======================================================================
:mod:`.states`             :func:`plot_path`, :func:`plot_states` (Fig. 3), :func:`plot_log`,
                           :func:`save_figure`
:mod:`.animation`          :func:`animate`: a GIF of the arm going through a joint trajectory
:mod:`.parts`              the building blocks: the Agg figure, the arm to draw, the axes
=========================  ======================================================================
"""

from .animation import animate
from .parts import draw_arm, log_robot
from .states import plot_log, plot_path, plot_states, save_figure

__all__ = [
    "animate",
    "draw_arm",
    "log_robot",
    "plot_log",
    "plot_path",
    "plot_states",
    "save_figure",
]
