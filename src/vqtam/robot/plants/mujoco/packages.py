"""``package://`` paths of a URDF resolved on disk, and the toolbox model of a URDF file.

ROS URDFs name their meshes ``package://NAME/path``; neither MuJoCo nor a plain XML reader knows
where package NAME lives. :func:`resolve_packages` rewrites each such path to the first file
that exists among

1. ``ROOT/NAME/path`` for every ``ROOT`` of ``package_path`` (the CLI's ``--package-path``), in
   order;
2. walking up from the file's folder: ``ANCESTOR/NAME/path``, then ``ANCESTOR/path`` (the
   ancestor is the package itself under another name, as rtb-data's
   ``abb_irb140_description`` holds the meshes its URDF calls ``abb_irb140_support``).

A path found nowhere is one ``ValueError`` naming it and where it was looked for.
"""

from __future__ import annotations

import functools
import io
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["resolve_packages", "toolbox_robot"]

_PACKAGE = re.compile(r"package://([^/\"'<>\s]+)/([^\"'<>\s]+)")


def resolve_packages(path, package_path: Sequence = ()) -> str:
    """The text of the file at ``path`` with every ``package://`` path made absolute.

    Raises
    ------
    ValueError
        A ``package://`` path that is no file in any of the places searched.
    """
    p = Path(path).resolve()
    text = p.read_text()
    roots = [Path(r) for r in package_path]

    def sub(m: re.Match) -> str:
        name, rest = m.group(1), m.group(2)
        candidates = [r / name / rest for r in roots]
        for a in p.parents:
            candidates += [a / name / rest, a / rest]
        for c in candidates:
            if c.is_file():
                return str(c)
        where = ", ".join(str(r) for r in roots) or "no --package-path"
        raise ValueError(
            f"{p.name}: package://{name}/{rest} is not a file under {where} nor under the "
            "file's folders; give the folder that holds the package with --package-path"
        )

    return _PACKAGE.sub(sub, text)


def toolbox_robot(path, package_path: Sequence = ()) -> Any:
    """A roboticstoolbox ``Robot`` of a URDF file (forward kinematics for the supervisor,
    the log's end-effector path and the figures), its meshes resolved; its collision
    geometry (:func:`~vqtam.robot.plants.arm_geometry.arm_geometry`) is the file's own."""
    import roboticstoolbox as rtb
    from roboticstoolbox.models.URDF.URDFRobot import URDF_file

    text = resolve_packages(path, package_path)
    elinks, name, _ = URDF_file(io.StringIO(text))
    robot = rtb.Robot(elinks, name=name)
    robot._vqtam_file = str(Path(path).resolve())
    robot._vqtam_geometry = functools.partial(_geometry, str(path), text)  # picklable
    return robot


def _geometry(path: str, text: str, robot: Any) -> Any:
    """The collision geometry of a URDF file's model: the file's own ``<collision>`` geoms
    (:func:`~vqtam.robot.plants.file_geometry.urdf_geometry`, which
    :func:`~vqtam.robot.plants.arm_geometry.arm_geometry` calls for the model)."""
    from ..file_geometry import urdf_geometry

    return urdf_geometry(robot, path, text)
