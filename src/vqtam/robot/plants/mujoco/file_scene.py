"""The MuJoCo scene of a file's arm collides through the supervisor's capsules, not its geoms.

MuJoCo's URDF import keeps the file's ``<collision>`` meshes and collides their convex hulls
(every geom ``contype = conaffinity = 1``: each link with every link but its parent).
:func:`use_capsules` makes the scene check what the supervisor checks
(:func:`vqtam.robot.plants.file_geometry.urdf_geometry`, the capsules that cover those same
meshes):

- the file's geoms become visual (``contype = conaffinity = 0``, group
  :data:`~vqtam.robot.plants.mujoco.geoms.ARM_GROUP`), MuJoCo Menagerie's split of visual and
  collision geoms; they are kept (``discardvisual`` off), so a link whose URDF gives no
  ``<inertial>`` keeps the mass MuJoCo infers from them (the model's dynamics do not change);
- each capsule is a collision geom (``collision{i}``, group ``COLLISION_GROUP``) in the body of
  its URDF link, or of the nearest ancestor MuJoCo kept when it fused a fixed link into its
  parent (the world for the base link), placed by the toolbox's frames (a fixed link's pose in
  its ancestor is the same at every configuration);
- the supervisor's self-collision pairs become explicit ``<pair>`` contacts
  (:func:`~vqtam.robot.plants.mujoco.geoms.add_self_pairs`) and adjacent bodies are excluded
  (``<exclude>``), as Menagerie's arms.

An MJCF arm's scene is made the same way from its capsules
(:func:`~vqtam.robot.plants.mujoco.file_geoms.mjcf_geometry`; its body links carry the MuJoCo
bodies' names and frames): the file's own ``<pair>`` contacts are removed (an explicit pair
collides whatever ``contype`` says) and its geoms named like the capsules (``collision3``, as
in the MJCF ``vqtam robot-xml`` writes) are renamed ``collision3_file``.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from .geoms import ARM_GROUP, add_capsules, add_self_pairs

__all__ = ["use_capsules"]


def _body(spec: Any, name: str) -> Any:
    try:
        return spec.body(name)
    except (KeyError, ValueError):  # pragma: no cover - older bindings raise
        return None


def use_capsules(spec: Any, robot: Any, geometry: Any) -> int:
    """Replace the file's collision geoms of ``spec`` by ``geometry``'s capsules (see the
    module docstring); returns the number of self-collision pairs added."""
    # the file's meshes stay: drawn, and the bodies' inertia where the file gives none
    spec.compiler.discardvisual = False
    for g in spec.geoms:
        g.contype, g.conaffinity, g.group = 0, 0, ARM_GROUP
        if re.fullmatch(r"collision\d+", g.name or ""):  # the capsules' names (an MJCF's own)
            g.name += "_file"
    for pair in list(spec.pairs):  # the file's own pairs collide whatever contype says
        spec.delete(pair)
    F = np.asarray(robot.fkine_all(np.zeros(int(robot.n))).A, dtype=float)
    by_number = {int(lk.number): lk for lk in robot.links}
    for k in sorted(set(int(f) for f in geometry.frame)):
        lk, body = by_number[k], None
        while lk is not None:
            body = _body(spec, lk.name)
            if body is not None:
                T_body = F[int(lk.number)]
                break
            lk = lk.parent
        if body is None:  # fused into the world: the base's frame is the world's
            body, T_body = spec.worldbody, np.eye(4)
        T = np.linalg.solve(T_body, F[k])  # the capsules' frame in the body's frame
        index = np.flatnonzero(geometry.frame == k)
        add_capsules(body, geometry, -1, T, moving=bool(geometry.link[index[0]] > 0), index=index)
    bodies = {b.name for b in spec.bodies}
    for lk in robot.links:  # each body and the body above it across one joint
        parent, joints = lk.parent, int(lk.isjoint)
        while parent is not None and parent.name not in bodies:
            joints += int(parent.isjoint)
            parent = parent.parent
        if lk.name in bodies and parent is not None and joints == 1:
            spec.add_exclude(bodyname1=parent.name, bodyname2=lk.name)
    return add_self_pairs(spec, geometry)
