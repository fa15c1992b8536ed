"""The supervisor's options of ``vqtam reproduce``: one per rule, its threshold or ``off``.

Degrees, millimetres and seconds at the command line; :func:`supervisor_from_args` turns them
into the radians and metres of :class:`vqtam.robot.Supervisor`. Every option is checked by its
argument type, so a bad value is one line naming the option and what was expected, exit 2,
before anything is loaded. The defaults are the library's (and so leave every study result
as it was).
"""

from __future__ import annotations

import argparse

import numpy as np

from .types import finite_float

__all__ = ["add_dense_options", "add_supervisor_options", "supervisor_from_args"]


def _words(text: str, words: tuple[str, ...]):
    return text if text in words else None


def _positive(text: str, unit: str, words: tuple[str, ...] = ("off",)) -> float | str:
    word = _words(text, words)
    if word is not None:
        return word
    try:
        value = finite_float(text)
    except argparse.ArgumentTypeError:
        value = None
    if value is None or value <= 0:
        alts = "".join(f", '{w}'" for w in words)
        raise argparse.ArgumentTypeError(f"expected a number > 0 ({unit}){alts}, got {text!r}")
    return value


def bound(unit: str, words: tuple[str, ...] = ("off",)):
    """An argument type: a number > 0 in ``unit`` or one of ``words``."""

    def parse(text: str):
        return _positive(text, unit, words)

    parse.__name__ = f"number ({unit})"
    return parse


def count(words: tuple[str, ...] = ("off",)):
    """An argument type: a whole number >= 1 or one of ``words``."""

    def parse(text: str):
        word = _words(text, words)
        if word is not None:
            return word
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            alts = "".join(f", '{w}'" for w in words)
            raise argparse.ArgumentTypeError(f"expected a whole number >= 1{alts}, got {text!r}")
        return value

    parse.__name__ = "count"
    return parse


def speeds(text: str):
    """Joint speed limits, deg/s: 'auto', 'puma', 'off', one number, or one per joint."""
    if text in ("auto", "puma", "off"):
        return text
    try:
        values = [finite_float(t) for t in text.split(",")]
    except argparse.ArgumentTypeError:
        values = []
    if not values or any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(
            "expected deg/s > 0 (one number, or one per joint, comma separated), 'auto', "
            f"'puma' or 'off', got {text!r}"
        )
    return values


def add_supervisor_options(s: argparse._ArgumentGroup) -> None:
    """The per-rule options (beyond obstacles, link radius, limits, step, novelty)."""
    s.add_argument(
        "--timeout",
        type=bound("seconds"),
        default=1.0,
        help="feedback timeout: a read may take this long, seconds, or 'off' (1)",
    )
    s.add_argument(
        "--command-timeout",
        type=bound("seconds"),
        default=10.0,
        help="a driver's command may take this long before the loop's watchdog stops the run "
        "(wall seconds), or 'off'; vqtam's simulators are called directly (10)",
    )
    s.add_argument(
        "--no-timestamp-check",
        action="store_true",
        help="switch the stale-measurement rule off (a timestamp not newer than the last)",
    )
    s.add_argument(
        "--max-speed-deg",
        type=speeds,
        default="auto",
        metavar="DEG_S",
        help="joint speed limits, deg/s (mm/s on a prismatic joint): one number, one per "
        "joint (comma separated), 'puma' "
        "(vqtam.robot.safety.supervisor.PUMA560_JOINT_SPEED), 'auto' (the plant's or its model's "
        "limits; none for the PUMA 560) or 'off' (auto)",
    )
    s.add_argument(
        "--speed-policy",
        choices=("stop", "scale"),
        default="stop",
        help="a setpoint whose motion would exceed --max-speed-deg: 'stop' (refuse it before "
        "it is sent, the default) or 'scale' (the plant stretches the motion in time to the "
        "speed and torque limits)",
    )
    s.add_argument(
        "--collision-geometry",
        choices=("mesh", "skeleton"),
        default="mesh",
        help="the arm's collision model: 'mesh' (capsules containing the link meshes, with "
        "self-collision; the default) or 'skeleton' (the frame-origin polyline, radius "
        "--link-radius)",
    )
    s.add_argument(
        "--no-swept",
        action="store_true",
        help="check collisions at the setpoints only, not along the motion between them",
    )
    s.add_argument(
        "--sweep-spacing-mm",
        type=bound("mm"),
        default=None,
        help="largest motion of any arm point between two configurations the swept check "
        "tests, millimetres (default: the link radius)",
    )
    s.add_argument(
        "--frozen-readings",
        type=count(),
        default=1,
        help="unchanged readings of a joint commanded to move that stop the run, or 'off' (1)",
    )
    s.add_argument(
        "--frozen-motion-deg",
        type=bound("degrees"),
        default=0.5,
        help="commanded motion since a joint's last change that counts as moving, degrees "
        "(a prismatic joint: the same number in mm) (0.5)",
    )
    s.add_argument(
        "--max-tracking-error-deg",
        type=bound("degrees"),
        default="off",
        help="bound on |measured - setpoint| per joint, degrees (a prismatic joint: the same "
        "number in mm), or 'off' (off)",
    )
    s.add_argument(
        "--echo-readings",
        type=count(("auto", "off")),
        default="auto",
        help="consecutive readings equal to the setpoint sent, exactly, that stop the run "
        "(a driver echoing its command), 'auto' (3 for a driver, off for the simulators) or "
        "'off' (auto)",
    )


def _off(value, scale: float | None = None):
    """None for 'off', other words as they are, numbers times ``scale`` (if given)."""
    if value == "off":
        return None
    if isinstance(value, str) or scale is None:
        return value
    return float(value) * scale


def supervisor_from_args(args: argparse.Namespace, obstacles: list, n_joints: int, prismatic=None):
    """The :class:`~vqtam.robot.Supervisor` of the options (degrees/mm -> radians/metres).

    A ``--...-deg`` number is the revolute joints' angle; a prismatic joint (``prismatic``,
    bool per joint) gets the same number in mm (:func:`vqtam.robot.plants.joint_units.
    per_joint`): one number by the supervisor's rule, a list per joint here."""
    from ..robot import Supervisor
    from ..robot.plants.joint_units import from_display
    from ..robot.safety.supervisor import PUMA560_JOINT_SPEED
    from .errors import CLIError

    step = _off(args.max_step_deg, np.pi / 180)
    speed = args.max_speed_deg
    if speed == "puma":
        if n_joints != len(PUMA560_JOINT_SPEED):
            raise CLIError(f"--max-speed-deg puma is for the PUMA 560's 6 joints, not {n_joints}")
        speed = PUMA560_JOINT_SPEED.copy()
    elif isinstance(speed, list):
        if len(speed) not in (1, n_joints):
            raise CLIError(
                f"--max-speed-deg: expected one number or {n_joints} (one per joint), got "
                f"{len(speed)}"
            )
        if len(speed) > 1:  # deg/s per revolute joint, mm/s per prismatic one
            pris = np.zeros(n_joints, bool) if prismatic is None else np.asarray(prismatic)
            speed = from_display(speed, pris)
        else:
            speed = float(np.deg2rad(speed[0]))
    else:
        speed = _off(speed, 1.0)
    spacing = _off(args.sweep_spacing_mm, 1e-3) if args.sweep_spacing_mm is not None else None
    return Supervisor(
        timeout=_off(args.timeout, 1.0),
        check_timestamps=not args.no_timestamp_check,
        limit_margin=float(np.deg2rad(args.limit_margin_deg)),
        obstacles=obstacles,
        link_radius=args.link_radius,
        max_joint_step=step,
        novelty_threshold=None if args.no_novelty else "auto",
        novelty_margin=float(np.deg2rad(args.novelty_margin_deg)),
        swept=not args.no_swept,
        sweep_spacing=spacing,
        speed_policy=getattr(args, "speed_policy", "stop"),
        geometry=getattr(args, "collision_geometry", "mesh"),
        max_joint_speed=speed,
        frozen_readings=_off(args.frozen_readings),
        frozen_motion=float(np.deg2rad(args.frozen_motion_deg)),
        max_tracking_error=_off(args.max_tracking_error_deg, np.pi / 180),
        echo_readings=_off(args.echo_readings),
        command_timeout=_off(args.command_timeout, 1.0),
    )


def add_dense_options(p: argparse.ArgumentParser) -> None:
    """``--dense MODE`` and its timing: reproduce at the plant's control rate (1 kHz)."""
    from ..robot.loop.dense import MODES

    d = p.add_argument_group("control rate (reproduce_dense)")
    d.add_argument(
        "--dense",
        choices=tuple(MODES),
        metavar="MODE",
        help="reproduce at the plant's control rate (1 kHz) instead of one settled setpoint "
        "per step: per_step (the model was trained on states one tick apart) or via_points "
        "(trained on states --via-period apart; the toolbox's jtraj in between)",
    )
    d.add_argument(
        "--via-period",
        type=bound("seconds"),
        metavar="S",
        help="via_points: seconds between the model's states, a whole number of ticks",
    )
    d.add_argument(
        "--duration",
        type=bound("seconds"),
        metavar="S",
        help="simulated seconds to reproduce (default: one lap of the training sequence)",
    )
