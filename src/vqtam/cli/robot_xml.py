"""``vqtam robot-xml``: write the MuJoCo PUMA 560 the plant simulates, as an MJCF file.

The file is the model :class:`vqtam.robot.plants.mujoco.MujocoPuma` builds with the same options
(payload, friction, mass and inertia errors, torque scale, obstacles), meshes inline; open it
in MuJoCo's viewer (``python -m mujoco.viewer --mjcf FILE``) to see what the runs simulate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .types import finite_float

__all__ = ["register"]


def _cmd_robot_xml(args: argparse.Namespace) -> int:
    from ..robot.plants.mujoco.model import PUMA_TORQUE_LIMITS, write_mjcf

    if args.torque_scale <= 0:
        raise ValueError(f"--torque-scale must be > 0, got {args.torque_scale}")
    out = write_mjcf(
        args.output,
        payload_kg=args.payload,
        mass_error_pct=args.mass_error_pct,
        inertia_error_pct=args.inertia_error_pct,
        friction=args.friction,
        torque_limits=tuple(t * args.torque_scale for t in PUMA_TORQUE_LIMITS),
        obstacles=args.obstacle,
        clearance=args.link_radius,
    )
    print(f"wrote {out} (open it with: python -m mujoco.viewer --mjcf {out})")
    return 0


def register(sub) -> None:
    """Add ``robot-xml`` to the ``vqtam`` parser."""
    p = sub.add_parser(
        "robot-xml",
        help="write the MuJoCo PUMA 560 model the mujoco plant simulates (MJCF)",
        description="Write the MJCF of the MuJoCo PUMA 560 exactly as `vqtam reproduce --plant "
        "mujoco` builds it with the same options; meshes inline, so the file stands alone.",
    )
    p.add_argument("-o", "--output", required=True, type=Path, help="the .xml file to write")
    p.add_argument("--payload", type=finite_float, default=0.0, metavar="KG", help="kg (0)")
    p.add_argument("--mass-error-pct", type=finite_float, default=0.0, help="percent (0)")
    p.add_argument("--inertia-error-pct", type=finite_float, default=0.0, help="percent (0)")
    p.add_argument("--friction", action="store_true", help="viscous + Coulomb friction")
    p.add_argument(
        "--torque-scale", type=finite_float, default=1.0, help="of the published maxima (1)"
    )
    p.add_argument("--obstacle", action="append", default=[], metavar="SPEC", help="repeatable")
    p.add_argument(
        "--link-radius", type=finite_float, default=0.05, help="clearance, metres (0.05)"
    )
    p.set_defaults(func=_cmd_robot_xml)
