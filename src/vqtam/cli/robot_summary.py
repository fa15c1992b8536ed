"""The summary lines of the robot verbs: errors per kind of joint, torque saturation, the video.

:mod:`vqtam.cli.robot_verbs` ends every run with one line; the pieces here keep its units
apart (revolute joints in deg, prismatic ones in mm, never a sum of the two,
:mod:`vqtam.robot.plants.joint_units`), say how often the torque was at a limit, and write the
MuJoCo run's video when ``--video`` asked for one.
"""

from __future__ import annotations

from pathlib import Path

from .errors import CLIError

__all__ = ["per_kind_text", "saturation_text", "write_video"]


def per_kind_text(desired, got, prismatic, metric) -> str:
    """``metric`` of the revolute joints in deg and of the prismatic ones in mm, never a sum
    of the two: ``"0.123 deg"`` or ``"0.123 deg (revolute), 0.456 mm (prismatic)"``."""
    from ..robot.plants.joint_units import per_kind

    d, g = per_kind(desired, prismatic), per_kind(got, prismatic)
    parts = {k: f"{float(metric(d[k], g[k])):.3f} {k}" for k in d}
    if len(parts) == 1:
        return next(iter(parts.values()))
    return f"{parts['deg']} (revolute), {parts['mm']} (prismatic)"


def saturation_text(log) -> str:
    """ "; torque at a limit in S of N physics steps" from the log (empty: not counted)."""
    sat, n = log.meta.get("torque_saturated_steps"), log.meta.get("physics_steps")
    if "torque_limits" in log.meta and log.meta["torque_limits"] is None:
        return "; no torque limits (--torque-limits none)"
    if sat is None or not n:
        return ""
    return f"; torque at a limit in {sat} of {n} physics steps ({sat / n:.1%})"


def write_video(plant, path: Path) -> None:
    """``--video``: render the MuJoCo run to ``path`` (no renderer: one line, no error)."""
    if not hasattr(plant, "trace") or not hasattr(plant, "model"):
        raise CLIError("--video needs --plant mujoco (use `vqtam plot --gif` for the others)")
    from ..robot.plants.mujoco.render import RenderUnavailable, render_run

    try:
        render_run(plant, path)
    except RenderUnavailable as exc:
        print(f"vqtam reproduce: no video: {exc}")
        return
    print(f"wrote {path}")
