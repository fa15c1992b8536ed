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
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .core import INITIAL_HELP
from .errors import CLIError
from .plant_options import add_plant_options, make_plant_from_args
from .requests import (
    MAX_FRAMES,
    MAX_PANELS,
    check_plot_outputs,
    refuse_memory_stop,
    subsample,
)
from .supervisor_options import add_dense_options, add_supervisor_options, supervisor_from_args
from .types import finite_float, gif_fps, nonneg_int, positive_int

__all__ = ["register"]


def _robot_name(args: argparse.Namespace) -> str:
    """The canonical name of ``--robot`` (a bad name is one line, exit 2)."""
    from ..robot.plants.arms import arm_name

    return arm_name(args.robot)


# ---------------------------------------------------------------------------- teach
def _cmd_teach(args: argparse.Namespace) -> int:
    from ..io import read_trajectory, write_trajectory
    from ..robot import EIGHT_NAMES, eight_for, read_joint_state_bag, resolve_arm
    from ..robot import teach as teach_fn
    from ..robot.loop.teach import TeachingFault
    from ..robot.paths.via_points import joint_via_points, read_via_points

    robot = _robot_name(args)
    if args.list:
        from ..robot.paths.placement import eight_listing

        print("\n".join(eight_listing(robot)))
        return 0
    sources = [s for s in (args.eight, args.csv, args.via, args.bag) if s is not None]
    if len(sources) != 1:
        raise CLIError(
            "give exactly one of --eight NAME, --csv FILE, --via FILE, --bag BAG "
            f"(eights: {', '.join(EIGHT_NAMES)})"
        )
    if args.output is None:
        raise CLIError("-o/--output is required (a .csv, .npy or .npz trajectory)")
    if args.bag is not None:
        _, positions, names = read_joint_state_bag(
            args.bag, topic=args.topic, joint_names=args.joints
        )
        states = positions[:: args.stride]
        columns = [f"{n}_rad" for n in names] if args.output.suffix.lower() == ".csv" else None
        write_trajectory(args.output, states, columns=columns)
        print(
            f"recorded {len(states)} states of {len(names)} joints from {args.bag} "
            f"({len(positions)} messages, every {args.stride}); wrote {args.output}"
        )
        return 0
    n_joints = resolve_arm(robot).n
    make_plant_from_args(args, None)  # an arm the plant cannot simulate fails before any IK
    if args.eight is not None:
        via = np.asarray(eight_for(robot, args.eight).joints)
        what = f"eight {args.eight}"
    elif args.via is not None:
        points, rpy = read_via_points(args.via)
        via = joint_via_points(robot, points, rpy)
        what = f"{len(via)} Cartesian via points of {args.via}"
    else:
        via, _ = read_trajectory(args.csv)
        what = str(args.csv)
        if via.shape[1] != n_joints:
            raise CLIError(
                f"{args.csv} has {via.shape[1]} columns; the {robot} needs {n_joints} joint "
                "angles (radians) per row"
            )
    plant = make_plant_from_args(args, via[0])
    try:
        states = teach_fn(plant, via)
    except TeachingFault as exc:
        raise CLIError(f"{exc} on the {args.plant} {robot}; nothing was written") from None
    write_trajectory(args.output, states)
    rms = _per_kind(via, states, plant.prismatic, lambda d, r: np.sqrt(np.mean((r - d) ** 2)))
    print(
        f"taught {len(states)} via points of {what} on the {args.plant} {robot} (RMS "
        f"deviation from the via points {rms}); wrote {args.output}"
    )
    return 0


def _per_kind(desired, got, prismatic, metric) -> str:
    """``metric`` of the revolute joints in deg and of the prismatic ones in mm, never a sum
    of the two: ``"0.123 deg"`` or ``"0.123 deg (revolute), 0.456 mm (prismatic)"``."""
    from ..robot.plants.joint_units import per_kind

    d, g = per_kind(desired, prismatic), per_kind(got, prismatic)
    parts = {k: f"{float(metric(d[k], g[k])):.3f} {k}" for k in d}
    if len(parts) == 1:
        return next(iter(parts.values()))
    return f"{parts['deg']} (revolute), {parts['mm']} (prismatic)"


# ---------------------------------------------------------------------------- reproduce
def _step_bound(text: str):
    if text in ("auto", "off"):
        return text
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, 'auto' or 'off', got {text!r}")
    return value


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..io import load, read_trajectory
    from ..metrics import nrmse
    from ..robot import eight_for, parse_obstacle, reproduce, resolve_arm

    obstacles = [parse_obstacle(s) for s in args.obstacle]  # bad specs fail before loading
    if getattr(args, "video", None) is not None:  # checked before the run, not after it
        if args.plant != "mujoco":
            raise CLIError("--video needs --plant mujoco (use `vqtam plot --gif` for the others)")
        from ..robot.plants.mujoco.render import check_video_path

        check_video_path(args.video)
    robot = _robot_name(args)
    n_joints = resolve_arm(robot).n
    model = load(args.model)
    if not callable(getattr(model, "predict_next", None)):
        raise CLIError(
            f"{args.model} holds a {type(model).__name__}, which cannot predict "
            "trajectories; train one with `vqtam fit ... --cyclic`"
        )
    if args.initial is not None:
        initial, _ = read_trajectory(args.initial)
        rows = getattr(model, "n_history_", model.memory)  # (memory - 1) lag + 1 states
        if len(initial) < rows:
            raise CLIError(
                f"--initial {args.initial} has {len(initial)} rows; the model needs "
                f"the last {rows} states"
            )
        initial = initial[-rows:]
    else:
        starts = getattr(model, "start_histories_", [])
        if args.start >= len(starts):
            raise CLIError(
                f"--start must be < {len(starts)} (training sequences), got {args.start}"
            )
        initial = starts[args.start]
    seqs = getattr(model, "training_sequences_", None)
    steps = args.steps
    if steps is None:
        steps = len(seqs[args.start]) if seqs else 8
    start = np.asarray(initial)[-1]
    meta = {"model_path": str(args.model), "plant_name": args.plant, "robot": robot}
    if getattr(args, "robot_file", None) is not None:
        # the file's arm: its joints count, its name is logged (the plant starts at the
        # initial state when it fits the file's joints and limits)
        plant = make_plant_from_args(args, None)
        n_joints, robot = plant.n_joints, plant.robot_name
        if start.shape == (n_joints,):
            try:
                plant.reset(start)
            except ValueError:
                pass  # reproduce() refuses the start, naming the joint
        meta.update(robot=robot, robot_file=str(args.robot_file), joints=plant.joint_names)
        if args.package_path:
            meta["package_path"] = [str(p) for p in args.package_path]
        supervisor = supervisor_from_args(args, obstacles, n_joints, plant.prismatic)
    else:
        from ..robot.plants.joint_units import prismatic_joints

        pris = prismatic_joints(resolve_arm(robot), n_joints)
        supervisor = supervisor_from_args(args, obstacles, n_joints, pris)
        # start the simulated arm at the initial state (reproduce() reports a malformed one,
        # e.g. a model trained on another arm's joints)
        plant = make_plant_from_args(args, start if start.shape == (n_joints,) else None)
    eight = eight_for(robot, args.eight) if args.eight else None
    if eight is not None:
        meta["eight"] = eight.name
    if args.dense is not None:
        return _reproduce_dense(args, model, plant, initial, supervisor, meta, seqs, robot)
    if args.via_period is not None or args.duration is not None:
        raise CLIError("--via-period and --duration need --dense MODE")
    log = reproduce(model, plant, initial, steps, supervisor, args.output, meta=meta)
    refuse_memory_stop(log, args.output)
    line = (
        f"{log.n_steps} of {steps} steps on the {args.plant} {robot}; stop: "
        f"{log.stop_reason} ({log.stop_message})"
    )
    if eight is not None and log.n_steps:
        des = eight.desired(log.n_steps, start=0)
        pris = plant.prismatic
        line += (
            f"; NRMSE vs {eight.name}: setpoints {_per_kind(des, log.setpoints, pris, nrmse)}"
            f", measured {_per_kind(des, log.measured, pris, nrmse)}"
        )
    per_step = 1e6 * float(np.median(log.model_time + log.supervisor_time)) if log.n_steps else 0
    print(
        line
        + f"; model + supervisor {per_step:.1f} us/step{_saturation(log)}; wrote {args.output}"
    )
    if getattr(args, "video", None) is not None:
        _write_video(plant, args.video)
    return 0


def _reproduce_dense(args, model, plant, initial, supervisor, meta, seqs, robot) -> int:
    """``reproduce --dense MODE``: :func:`vqtam.robot.reproduce_dense` at the plant's rate."""
    from ..robot.loop.dense import reproduce_dense

    if args.steps is not None:
        raise CLIError("--steps counts settled setpoints; with --dense give --duration SECONDS")
    if args.dense == "via_points" and args.via_period is None:
        raise CLIError("--dense via_points needs --via-period SECONDS (between the via points)")
    if args.dense == "per_step" and args.via_period is not None:
        raise CLIError("--via-period is for --dense via_points")
    dt = plant.dt
    duration = args.duration
    if duration is None:
        n = len(seqs[args.start]) if seqs else 1
        duration = n * (args.via_period if args.dense == "via_points" else dt)
    from .guards import check_ticks

    what = f"the default --duration (one lap, {duration:g} s)"
    check_ticks(duration, what if args.duration is None else f"--duration {duration:g}", dt)
    try:
        log = reproduce_dense(
            model,
            plant,
            initial,
            duration,
            args.dense,
            via_period=args.via_period,
            supervisor=supervisor,
            log_path=args.output,
            meta=meta,
        )
    except (TypeError, ValueError) as exc:
        raise CLIError(str(exc)) from None
    refuse_memory_stop(log, args.output)
    n_ticks = round(duration / dt)
    per_tick = 1e6 * float(np.median(log.step_time)) if log.n_steps else 0.0
    rate = getattr(plant, "realtime_factor", None)
    speed = f", {rate:.0f}x real time" if rate is not None and np.isfinite(rate) else ""
    print(
        f"{log.n_steps} of {n_ticks} control ticks ({args.dense}, {1 / dt:g} Hz) on the "
        f"{args.plant} {robot}; stop: {log.stop_reason} ({log.stop_message}); {per_tick:.1f} "
        f"us/tick{speed}{_saturation(log)}; wrote {args.output}"
    )
    if getattr(args, "video", None) is not None:
        _write_video(plant, args.video)
    return 0


def _saturation(log) -> str:
    """ "; torque at a limit in S of N physics steps" from the log (empty: not counted)."""
    sat, n = log.meta.get("torque_saturated_steps"), log.meta.get("physics_steps")
    if "torque_limits" in log.meta and log.meta["torque_limits"] is None:
        return "; no torque limits (--torque-limits none)"
    if sat is None or not n:
        return ""
    return f"; torque at a limit in {sat} of {n} physics steps ({sat / n:.1%})"


def _write_video(plant, path: Path) -> None:
    if not hasattr(plant, "trace") or not hasattr(plant, "model"):
        raise CLIError("--video needs --plant mujoco (use `vqtam plot --gif` for the others)")
    from ..robot.plants.mujoco.render import RenderUnavailable, render_run

    try:
        render_run(plant, path)
    except RenderUnavailable as exc:
        print(f"vqtam reproduce: no video: {exc}")
        return
    print(f"wrote {path}")


# ---------------------------------------------------------------------------- plot
def _cmd_plot(args: argparse.Namespace) -> int:
    from ..robot import eight_for, read_log
    from ..robot import figures as F

    out = args.output or args.log.with_suffix(".png")
    if args.output is None:  # the default output is checked like a named one
        check_plot_outputs(args, out)
    log = read_log(args.log)
    robot = F.log_robot(log, args.robot)
    name = args.eight or log.meta.get("eight")
    eight = eight_for(robot, name) if name else None
    title = f"{args.log.name}: {log.n_steps} steps, stop {log.stop_reason}"
    F.save_figure(F.plot_log(log, eight, robot=robot, title=title), out)
    written = [str(out)]
    traj = log.trajectory(include_start=True)
    if args.states is not None:
        panels = subsample(traj, MAX_PANELS, "--states", "panels")
        F.save_figure(F.plot_states(panels, desired=eight, robot=robot, title=title), args.states)
        written.append(str(args.states))
    if args.gif is not None:
        frames = subsample(traj, MAX_FRAMES, "--gif", "frames")
        F.animate(frames, args.gif, desired=eight, robot=robot, fps=args.fps, title=title)
        written.append(str(args.gif))
    print("wrote " + ", ".join(written))
    return 0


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
    p.set_defaults(func=_cmd_teach)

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
    p.set_defaults(func=_cmd_reproduce)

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
    p.set_defaults(func=_cmd_plot)
