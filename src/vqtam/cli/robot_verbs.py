"""What the robot verbs do: ``vqtam teach``, ``vqtam reproduce`` (and ``--dense``), ``vqtam plot``.

The running half of :mod:`vqtam.cli.robot` (which builds their arguments): each ``cmd_*`` takes
the parsed arguments, checks what argparse cannot (one source, a model that predicts, the
``--dense`` flags), runs the library and prints one summary line
(:mod:`vqtam.cli.robot_summary`). Errors the user can fix are a :class:`CLIError` (one line,
exit 2).
"""

from __future__ import annotations

import argparse

import numpy as np

from .errors import CLIError
from .plant_options import make_plant_from_args
from .requests import (
    MAX_FRAMES,
    MAX_PANELS,
    check_plot_outputs,
    refuse_memory_stop,
    subsample,
)
from .robot_summary import per_kind_text, saturation_text, write_video
from .supervisor_options import supervisor_from_args

__all__ = ["cmd_plot", "cmd_reproduce", "cmd_teach"]


def _robot_name(args: argparse.Namespace) -> str:
    """The canonical name of ``--robot`` (a bad name is one line, exit 2)."""
    from ..robot.plants.arms import arm_name

    return arm_name(args.robot)


# ---------------------------------------------------------------------------- teach
def cmd_teach(args: argparse.Namespace) -> int:
    """``vqtam teach``: record the states the arm reaches (or a bag's), write a trajectory."""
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
    rms = per_kind_text(via, states, plant.prismatic, lambda d, r: np.sqrt(np.mean((r - d) ** 2)))
    print(
        f"taught {len(states)} via points of {what} on the {args.plant} {robot} (RMS "
        f"deviation from the via points {rms}); wrote {args.output}"
    )
    return 0


# ---------------------------------------------------------------------------- reproduce
def cmd_reproduce(args: argparse.Namespace) -> int:
    """``vqtam reproduce``: the closed loop of Fig. 2 under the supervisor, write the log."""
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
            f"; NRMSE vs {eight.name}: setpoints {per_kind_text(des, log.setpoints, pris, nrmse)}"
            f", measured {per_kind_text(des, log.measured, pris, nrmse)}"
        )
    per_step = 1e6 * float(np.median(log.model_time + log.supervisor_time)) if log.n_steps else 0
    print(
        line
        + f"; model + supervisor {per_step:.1f} us/step{saturation_text(log)}; wrote {args.output}"
    )
    if getattr(args, "video", None) is not None:
        write_video(plant, args.video)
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
        f"us/tick{speed}{saturation_text(log)}; wrote {args.output}"
    )
    if getattr(args, "video", None) is not None:
        write_video(plant, args.video)
    return 0


# ---------------------------------------------------------------------------- plot
def cmd_plot(args: argparse.Namespace) -> int:
    """``vqtam plot``: the figures (and GIF) of a reproduction log."""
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
