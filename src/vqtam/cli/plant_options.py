"""The simulated plant's options of the robot verbs (``--plant``, ``--robot``, ...).

Shared by ``vqtam teach`` and ``vqtam reproduce``: :func:`add_plant_options` declares them,
:func:`make_plant_from_args` builds the plant (``--robot-file``: a URDF/MJCF arm in MuJoCo).
Angles in degrees where the option says so (``--...-deg``), kilograms, seconds.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .errors import CLIError
from .supervisor_options import bound
from .types import finite_float

__all__ = ["add_plant_options", "make_plant_from_args", "torque_limits_arg"]


def torque_limits_arg(text: str):
    """``--torque-limits``: "auto", "none" (None: no limits), or N m per joint (one for all)."""
    low = text.strip().lower()
    if low in ("auto", "none"):
        return None if low == "none" else "auto"
    try:
        values = [float(t) for t in text.split(",")]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(
            f"expected 'auto', 'none' or positive torques in N m (T1,...,Tn or one for all), "
            f"got {text!r}"
        )
    return values[0] if len(values) == 1 else values


def _plant_kwargs(args: argparse.Namespace, q0) -> dict:
    if args.plant == "kinematic":
        return {"tracking_std_deg": args.tracking_std_deg, "random_state": args.seed, "q0": q0}
    if args.plant == "mujoco":
        return {
            "payload_kg": args.payload,
            "mass_error_pct": args.mass_error_pct,
            "inertia_error_pct": args.inertia_error_pct,
            "friction": args.friction,
            "torque_scale": args.torque_scale,
            "settle_time": args.settle_time,
            "obstacles": getattr(args, "obstacle", []),
            "clearance": getattr(args, "link_radius", 0.05),
            "random_state": args.seed,
            "record": getattr(args, "video", None) is not None,
            "max_following_error_deg": _following(args),
            "q0": q0,
        }
    return {
        "payload_kg": args.payload,
        "mass_error_pct": args.mass_error_pct,
        "inertia_error_pct": args.inertia_error_pct,
        "friction": args.friction,
        "controller": args.controller,
        "settle_time": args.settle_time,
        "torque_limits": getattr(args, "torque_limits", "auto"),
        "q0": q0,
    }


def _following(args: argparse.Namespace):
    value = getattr(args, "max_following_error_deg", 1.5)
    return None if value == "off" else value


#: Plant options and the plants that apply them: (attribute, flag, default, plants). Any
#: other plant refuses the option in one line rather than drop it (issue 16, item 5).
_APPLIED_BY = (
    ("tracking_std_deg", "--tracking-std-deg", 0.5, ("kinematic",)),
    ("controller", "--controller", "computed_torque", ("dynamic",)),
    ("torque_scale", "--torque-scale", 1.0, ("mujoco",)),
    ("payload", "--payload", 0.0, ("dynamic", "mujoco")),
    ("mass_error_pct", "--mass-error-pct", 0.0, ("dynamic", "mujoco")),
    ("inertia_error_pct", "--inertia-error-pct", 0.0, ("dynamic", "mujoco")),
    ("friction", "--friction", False, ("dynamic", "mujoco")),
    ("settle_time", "--settle-time", 1.0, ("dynamic", "mujoco")),
)


def _refuse_unapplied(args: argparse.Namespace) -> None:
    """An option the chosen plant does not apply is one line naming it, never dropped."""
    for attr, flag, default, plants in _APPLIED_BY:
        if args.plant not in plants and getattr(args, attr, default) != default:
            raise CLIError(
                f"{flag} is not applied by the {args.plant} plant (only by "
                f"{' and '.join(plants)}); drop it, or choose --plant {plants[0]}"
            )


def make_plant_from_args(args: argparse.Namespace, q0):
    """The plant of ``--plant`` (``--robot-file``: a URDF/MJCF arm in MuJoCo)."""
    from ..robot import make_plant

    _refuse_unapplied(args)
    if getattr(args, "robot_file", None) is not None:
        if args.plant != "mujoco":
            raise CLIError("--robot-file needs --plant mujoco")
        from ..robot.plants.mujoco import plant_from_file

        _refuse_for_file(args)
        kw = _plant_kwargs(args, q0)
        keep = ("settle_time", "random_state", "record", "max_following_error_deg", "q0")
        keep += ("obstacles", "clearance")
        encoders = {}
        if getattr(args, "encoder_counts", None) is not None:
            encoders["counts_per_rev"] = args.encoder_counts
        if getattr(args, "encoder_noise_counts", None) is not None:
            encoders["encoder_noise_counts"] = args.encoder_noise_counts
        try:
            return plant_from_file(
                args.robot_file,
                package_path=getattr(args, "package_path", None) or (),
                torque_limits=getattr(args, "torque_limits", "auto"),
                **encoders,
                **{k: kw[k] for k in keep},
            )
        except ValueError as exc:
            if "counts" not in str(exc):
                raise
            raise CLIError(
                str(exc)
                .replace("encoder_noise_counts", "--encoder-noise-counts")
                .replace("counts_per_rev", "--encoder-counts")
            ) from None
    for flag in ("encoder_counts", "encoder_noise_counts"):
        if getattr(args, flag, None) is not None:
            raise CLIError(
                f"--{flag.replace('_', '-')} is applied to a --robot-file arm only (the "
                "MuJoCo PUMA has its own encoders: 1000 counts per motor turn through its "
                "gears); drop it"
            )
    if args.plant != "dynamic" and getattr(args, "torque_limits", "auto") != "auto":
        raise CLIError(
            f"--torque-limits is not applied to the {args.plant} plant ("
            + ("it has no motors" if args.plant == "kinematic" else "the MuJoCo PUMA's are the "
               "published maxima: scale them with --torque-scale")
            + "); drop the option"
        )  # fmt: skip
    return make_plant(args.plant, robot=args.robot, **_plant_kwargs(args, q0))


#: Options the MuJoCo plant of a --robot-file cannot apply: (attribute, flag, default).
_NOT_FOR_FILES = (
    ("payload", "--payload", 0.0),
    ("mass_error_pct", "--mass-error-pct", 0.0),
    ("inertia_error_pct", "--inertia-error-pct", 0.0),
    ("friction", "--friction", False),
    ("torque_scale", "--torque-scale", 1.0),
)


def _refuse_for_file(args: argparse.Namespace) -> None:
    """A plant option the file's arm would drop is one line, never silently ignored."""
    robot = getattr(args, "robot", "Puma560")
    if robot != "Puma560":
        raise CLIError(
            f"--robot {robot} and --robot-file {args.robot_file} name two arms; the file's arm "
            "is simulated: drop --robot"
        )
    for attr, flag, default in _NOT_FOR_FILES:
        if getattr(args, attr, default) != default:
            raise CLIError(
                f"{flag} is not applied to a --robot-file arm (its masses, friction and torque "
                "limits are the file's); edit the file, or drop the option"
            )


def add_plant_options(p: argparse.ArgumentParser) -> None:
    from ..robot.plants.arms import ARM_NAMES
    from ..robot.plants.dynamic import CONTROLLERS

    g = p.add_argument_group("simulated plant")
    g.add_argument(
        "--robot",
        default="Puma560",
        metavar="NAME",
        help=f"the arm: {', '.join(ARM_NAMES)} (default Puma560; the dynamic plant needs a "
        "model with plausible masses: Puma560, Panda, UR3, UR5, UR10)",
    )
    g.add_argument(
        "--plant",
        choices=("kinematic", "dynamic", "mujoco"),
        default="kinematic",
        help="kinematic: setpoint + Gaussian tracking error; dynamic: the toolbox's "
        "dynamics at 1 kHz; mujoco: MuJoCo with torque limits, encoders and per-step "
        "collision checks (default kinematic)",
    )
    g.add_argument(
        "--torque-scale",
        type=finite_float,
        default=1.0,
        help="mujoco: torque limits as a fraction of the published PUMA 560 maxima (1)",
    )
    g.add_argument(
        "--torque-limits",
        type=torque_limits_arg,
        default="auto",
        metavar="auto|none|T1,...,Tn",
        help="dynamic, --robot-file: motor torque limits, N m per joint (one for all); auto: "
        "the arm's model's (the PUMA's published maxima, a URDF's effort, an MJCF's actuator "
        "ranges; an arm with none or placeholders is refused); none: no limits (auto)",
    )
    g.add_argument(
        "--robot-file",
        type=Path,
        metavar="FILE",
        help="mujoco: simulate the arm of this URDF or MJCF file instead of the PUMA 560",
    )
    g.add_argument(
        "--encoder-counts",
        type=finite_float,
        metavar="N",
        help="--robot-file: encoder counts per joint revolution (quantise every joint as "
        "the PUMA's encoders do; default: joints read exactly, the file gives no resolution)",
    )
    g.add_argument(
        "--encoder-noise-counts",
        type=finite_float,
        metavar="SD",
        help="--robot-file: encoder noise before rounding, counts (0.5 with --encoder-counts)",
    )
    g.add_argument(
        "--package-path",
        type=Path,
        action="append",
        metavar="DIR",
        help="--robot-file: a folder holding the ROS packages its package:// paths name "
        "(repeatable; the file's own folders are searched after)",
    )
    g.add_argument(
        "--tracking-std-deg",
        type=finite_float,
        default=0.5,
        help="kinematic: tracking error std, degrees (mm on a prismatic joint) (0.5)",
    )
    g.add_argument(
        "--payload",
        type=finite_float,
        default=0.0,
        metavar="KG",
        help="dynamic/mujoco: payload at the tool, kg (0)",
    )
    g.add_argument(
        "--mass-error-pct",
        type=finite_float,
        default=0.0,
        help="dynamic: link mass error, percent (0)",
    )
    g.add_argument(
        "--inertia-error-pct",
        type=finite_float,
        default=0.0,
        help="dynamic: link inertia error, percent (0)",
    )
    g.add_argument("--friction", action="store_true", help="dynamic: viscous + Coulomb friction")
    g.add_argument(
        "--controller",
        choices=tuple(CONTROLLERS),
        default="computed_torque",
        help="dynamic: joint controller (computed_torque)",
    )
    g.add_argument(
        "--settle-time",
        type=finite_float,
        default=1.0,
        help="dynamic: simulated seconds per setpoint (1.0)",
    )
    g.add_argument("--seed", type=int, default=0, help="kinematic: tracking error seed (0)")
    g.add_argument(
        "--max-following-error-deg",
        type=bound("degrees"),
        default=1.5,
        help="mujoco: the drive trips when a joint ends a command (or a control tick) farther "
        "than this from its setpoint, degrees (mm on a slide joint), or 'off' (1.5)",
    )
