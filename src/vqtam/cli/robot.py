"""Robot verbs: ``vqtam teach``, ``vqtam reproduce``, ``vqtam plot``.

The loop of the paper's Fig. 2 on a simulated arm (the PUMA 560 unless ``--robot NAME``),
from the command line::

    vqtam teach --eight vertical_gerono -o eight.csv        # walk-through teaching
    vqtam fit eight.csv --cyclic -o model.npz               # train (vqtam.cli.core)
    vqtam reproduce model.npz --plant dynamic --payload 2 --eight vertical_gerono -o run.csv
    vqtam plot run.csv --gif run.gif                        # Fig. 3-style figures
    vqtam teach --robot Panda --via points.csv -o taught.csv  # Cartesian via points

Angles in files are radians (metres on a prismatic joint); flags that take degrees say so
(``--...-deg``) and give a prismatic joint the same number in millimetres
(:mod:`vqtam.robot.plants.joint_units`); summaries report deg and mm apart.

This module builds the verbs' arguments (:func:`register`); what they do is
:mod:`vqtam.cli.robot_verbs`, the summary lines they print :mod:`vqtam.cli.robot_summary`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .core import INITIAL_HELP
from .plant_options import add_plant_options
from .robot_verbs import cmd_plot, cmd_reproduce, cmd_teach
from .supervisor_options import add_dense_options, add_supervisor_options
from .types import finite_float, gif_fps, nonneg_int, positive_int

__all__ = ["register"]


def _step_bound(text: str):
    """``--max-step-deg``: a number > 0, ``"auto"`` or ``"off"``."""
    if text in ("auto", "off"):
        return text
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, 'auto' or 'off', got {text!r}")
    return value


def register(sub) -> None:
    """Add ``teach``, ``reproduce`` and ``plot`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "teach",
        help="walk-through teaching: record the states a simulated arm reaches",
        description="Guide a simulated arm (--robot, default the PUMA 560) through one of the "
        "four figure-eights (placed in its workspace), the joint via points of a CSV (radians, "
        "one column per joint) or the Cartesian via points of a CSV (--via: x,y,z metres, "
        "optionally roll,pitch,yaw radians, solved by the toolbox's ikine_LM) and record the "
        "measured states; or record the joint states of a ROS 2 bag (sensor_msgs/JointState). "
        "Writes a trajectory file for `vqtam fit`.",
    )
    src = p.add_argument_group("source (one of)")
    src.add_argument("--eight", metavar="NAME", help="one of the four eights (see --list)")
    src.add_argument("--csv", type=Path, metavar="FILE", help="joint via points, radians")
    src.add_argument(
        "--via",
        type=Path,
        metavar="FILE",
        help="Cartesian via points: CSV of x,y,z[,roll,pitch,yaw] (metres, radians; "
        "header optional, roll_deg.. for degrees)",
    )
    src.add_argument("--bag", type=Path, metavar="BAG", help="ROS 2 bag of JointState")
    src.add_argument("--list", action="store_true", help="list the eights and exit")
    p.add_argument("-o", "--output", type=Path, help=".csv, .npy or .npz trajectory")
    b = p.add_argument_group("bag")
    b.add_argument("--topic", help="JointState topic (default: the only one)")
    b.add_argument(
        "--joints",
        type=lambda s: [n.strip() for n in s.split(",") if n.strip()],
        help="joint names to keep, in order, comma separated",
    )
    b.add_argument("--stride", type=positive_int, default=1, help="keep every N-th message")
    add_plant_options(p)
    p.set_defaults(func=cmd_teach)

    p = sub.add_parser(
        "reproduce",
        help="closed-loop reproduction on a simulated arm under the safety supervisor",
        description="The paper's Fig. 2: the model predicts the next setpoint from the measured "
        "joints, the simulated arm (--robot) moves, the measurement is fed back; the supervisor "
        "stops the loop on a fault. The log (CSV or NPZ) is written however the run ends.",
    )
    p.add_argument("model", type=Path, metavar="MODEL")
    p.add_argument("-o", "--output", required=True, type=Path, help="log file, .csv or .npz")
    p.add_argument("--steps", type=nonneg_int, help="setpoints (default: one lap)")
    p.add_argument("--start", type=nonneg_int, default=0, help="training sequence to start (0)")
    p.add_argument("--initial", type=Path, help=INITIAL_HELP.format(what="run"))
    p.add_argument("--eight", metavar="NAME", help="report the NRMSE against this eight")
    add_plant_options(p)
    s = p.add_argument_group("supervisor")
    s.add_argument(
        "--obstacle",
        action="append",
        default=[],
        metavar="SPEC",
        help="floor:z=Z | sphere:X,Y,Z,R | box:XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (metres; repeatable)",
    )
    s.add_argument(
        "--link-radius", type=finite_float, default=0.05, help="clearance, metres (0.05)"
    )
    s.add_argument(
        "--limit-margin-deg",
        type=finite_float,
        default=2.0,
        help="margin inside the joint limits, degrees (a prismatic joint: the same number in "
        "mm) (2)",
    )
    s.add_argument(
        "--max-step-deg",
        type=_step_bound,
        default="auto",
        help="bound on a setpoint step per joint, degrees (mm on a prismatic joint), 'auto' "
        "(from the "
        "training data) or 'off' (auto)",
    )
    s.add_argument(
        "--novelty-margin-deg",
        type=finite_float,
        default=5.0,
        help="novelty threshold = 3 x training quantisation error + this, degrees (5)",
    )
    s.add_argument("--no-novelty", action="store_true", help="switch the novelty rule off")
    add_supervisor_options(s)
    add_dense_options(p)
    p.add_argument(
        "--video",
        type=Path,
        metavar="GIF",
        help="mujoco: render the run offscreen to a .gif (or .mp4 with imageio)",
    )
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "plot",
        help="figures of a reproduction log (3-D path with the arm, joints; states; GIF)",
        description="Draw a reproduction log: the 3-D end-effector path desired vs reproduced "
        "with numbered states and the arm (the log's --robot), the joint angles against the "
        "steps; optionally the paper's Fig. 3 (one panel per state) and a GIF.",
    )
    p.add_argument("log", type=Path, metavar="LOG")
    p.add_argument("-o", "--output", type=Path, help="PNG (default: LOG with .png)")
    p.add_argument("--eight", metavar="NAME", help="desired eight (default: from the log)")
    p.add_argument(
        "--robot", metavar="NAME", help="the arm to draw (default: the log's, else Puma560)"
    )
    p.add_argument("--states", type=Path, metavar="PNG", help="also the Fig. 3 panels")
    p.add_argument("--gif", type=Path, metavar="GIF", help="also an animation")
    p.add_argument("--fps", type=gif_fps, default=4.0, help="GIF frames per second (4)")
    p.set_defaults(func=cmd_plot)
