"""What a MuJoCo spec of an arm is made of: meshes from STL files, obstacles, a payload.

:func:`read_stl` reads the link meshes; :func:`add_obstacles` turns
:mod:`vqtam.robot.plants.obstacles` into world geoms that only the arm collides with
(``margin = gap = clearance``); :func:`add_payload` welds a ball to the flange. The PUMA 560
itself is assembled from them in :mod:`vqtam.robot.plants.mujoco.model`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from ..obstacles import Box, Floor, Obstacle, Sphere, parse_obstacle

__all__ = [
    "ARM_GROUP",
    "COLLISION_GROUP",
    "OBSTACLE_GROUP",
    "SELF_MARGIN",
    "add_capsules",
    "add_obstacles",
    "add_payload",
    "add_self_pairs",
    "read_stl",
]

#: Geom groups: the arm's meshes (visual), the obstacles, the arm's collision capsules (for
#: rendering filters: MuJoCo's viewer shows groups 0-2 by default, so the capsules are hidden).
ARM_GROUP, OBSTACLE_GROUP, COLLISION_GROUP = 1, 2, 3

_ARM_RGBA = (0.55, 0.58, 0.62, 1.0)
_OBSTACLE_RGBA = (0.85, 0.25, 0.2, 0.6)


def _mujoco():
    """The ``mujoco`` module, or an ImportError that says how to install it."""
    try:
        import mujoco
    except ImportError:  # pragma: no cover - the robot extra installs it
        raise ImportError(
            "the MuJoCo plant needs the `mujoco` package: pip install 'vqtam[robot]'"
        ) from None
    return mujoco


def read_stl(path) -> np.ndarray:
    """Triangles of an STL file (ASCII or binary), shape (n_triangles, 3, 3), file units.

    Raises
    ------
    FileNotFoundError, ValueError
        A missing file; a file that is neither binary nor ASCII STL.
    """
    path = Path(path)
    raw = path.read_bytes()
    if raw[:5] == b"solid" and b"facet" in raw[:512]:
        v = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", raw)
        tri = np.array(v, dtype=float).reshape(-1, 3, 3) if v else np.empty((0, 3, 3))
    else:
        if len(raw) < 84:
            raise ValueError(f"{path} is not an STL file ({len(raw)} bytes)")
        n = int(np.frombuffer(raw[80:84], "<u4")[0])
        if len(raw) < 84 + 50 * n:
            raise ValueError(f"{path} is a truncated binary STL ({n} triangles announced)")
        rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        tri = np.frombuffer(raw[84 : 84 + 50 * n], dtype=rec)["v"].astype(float)
    if not len(tri):
        raise ValueError(f"{path} holds no triangles")
    return tri


def _quat(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix ``R`` (3, 3)."""
    mj = _mujoco()
    q = np.zeros(4)
    mj.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _add_mesh(spec: Any, body: Any, name: str, tri: np.ndarray, T: np.ndarray) -> None:
    """Add a visual mesh geom (triangles in frame T of ``body``); it collides with nothing."""
    mj = _mujoco()
    mesh = spec.add_mesh(name=name)
    mesh.uservert = tri.reshape(-1).tolist()
    mesh.userface = np.arange(tri.shape[0] * 3).tolist()
    body.add_geom(
        name=name,
        type=mj.mjtGeom.mjGEOM_MESH,
        meshname=name,
        pos=T[:3, 3],
        quat=_quat(T[:3, :3]),
        rgba=_ARM_RGBA,
        contype=0,
        conaffinity=0,
        group=ARM_GROUP,
    )


def add_capsules(
    body: Any, geometry: Any, link: int, T: np.ndarray, moving: bool = True, index=None
) -> None:
    """Add the collision capsules of ``link`` (``geometry``: an :class:`~vqtam.robot.
    arm_geometry.ArmGeometry`, capsules in the link's frame) to ``body``, whose frame holds
    the link's frame at ``T`` (4, 4). ``moving=False`` (the pedestal): no contacts with
    obstacles (its self-collision pairs are explicit, :func:`add_self_pairs`). ``index``:
    these capsules instead of the link's (a file arm's capsules of one URDF link)."""
    mj = _mujoco()
    for c in np.flatnonzero(geometry.link == link) if index is None else index:
        a = T[:3, :3] @ geometry.p0[c] + T[:3, 3]
        b = T[:3, :3] @ geometry.p1[c] + T[:3, 3]
        kind = mj.mjtGeom.mjGEOM_CAPSULE
        if np.linalg.norm(b - a) < 1e-9:  # a ball: MuJoCo's capsule needs a length
            kind, size, place = mj.mjtGeom.mjGEOM_SPHERE, [geometry.radius[c], 0, 0], {"pos": a}
        else:
            size = [geometry.radius[c], 0, 0]
            place = {"fromto": np.concatenate([a, b])}
        body.add_geom(
            name=f"collision{c}",
            type=kind,
            size=size,
            rgba=(0.2, 0.6, 0.9, 0.3),
            contype=1 if moving else 0,
            conaffinity=0,
            group=COLLISION_GROUP,
            mass=0.0,
            density=0.0,
            **place,
        )


#: Metres: a self-collision pair of the arm's capsules closer than this is a contact in
#: MuJoCo (``margin = gap``: reported, no force before penetration); the supervisor's
#: smallest self spacing (:meth:`vqtam.robot.safety.arm_collision.ArmCollision.self_spacing`).
SELF_MARGIN = 1e-3


def add_self_pairs(spec: Any, geometry: Any) -> int:
    """The supervisor's self-collision pairs (``geometry.pairs``) as explicit MuJoCo
    ``<pair>`` contacts between the capsules ``collision{i}`` and ``collision{j}``.

    Links adjacent in the chain, and pairs built into each other at the reference poses, are
    not in ``geometry.pairs`` (:mod:`vqtam.robot.plants.arm_geometry`), so they never touch in
    MuJoCo either: the same pairs, the same capsules, the same verdict. Returns the count.
    """
    for i, j in np.asarray(geometry.pairs, dtype=int).reshape(-1, 2):
        spec.add_pair(
            name=f"self{i}_{j}",
            geomname1=f"collision{i}",
            geomname2=f"collision{j}",
            margin=SELF_MARGIN,
            gap=SELF_MARGIN,
        )
    return len(geometry.pairs)


def add_obstacles(spec: Any, obstacles, clearance: float) -> list[str]:
    """Obstacles as world geoms that collide with the arm only; returns their geom names.

    ``margin = gap = clearance``: a pair closer than the clearance becomes a contact in
    ``MjData.contact`` with its distance, but pushes only once the geoms penetrate.
    """
    mj = _mujoco()
    names = []
    common = {
        "contype": 0,
        "conaffinity": 1,
        "margin": clearance,
        "gap": clearance,
        "rgba": _OBSTACLE_RGBA,
        "group": OBSTACLE_GROUP,
    }
    for k, spec_or_obs in enumerate(obstacles):
        obs: Obstacle = parse_obstacle(spec_or_obs)
        name = f"obstacle{k}"
        if isinstance(obs, Floor):
            spec.worldbody.add_geom(
                name=name,
                type=mj.mjtGeom.mjGEOM_PLANE,
                pos=[0.0, 0.0, obs.z],
                size=[0.0, 0.0, 0.05],
                **common,
            )
        elif isinstance(obs, Sphere):
            spec.worldbody.add_geom(
                name=name,
                type=mj.mjtGeom.mjGEOM_SPHERE,
                pos=list(obs.center),
                size=[obs.radius, 0.0, 0.0],
                **common,
            )
        elif isinstance(obs, Box):
            lo, hi = np.asarray(obs.lower), np.asarray(obs.upper)
            spec.worldbody.add_geom(
                name=name,
                type=mj.mjtGeom.mjGEOM_BOX,
                pos=((lo + hi) / 2).tolist(),
                size=((hi - lo) / 2).tolist(),
                **common,
            )
        else:
            raise TypeError(f"obstacle {obs!r}: the MuJoCo plant knows floor, sphere and box")
        names.append(name)
    return names


def add_payload(spec: Any, body: Any, payload_kg: float, position) -> None:
    """A payload body welded to ``body`` at ``position`` (3,) m, a 4 cm ball of ``payload_kg``."""
    mj = _mujoco()
    r = 0.04
    pl = body.add_body(
        name="payload",
        pos=list(position),
        ipos=[0.0, 0.0, 0.0],
        mass=payload_kg,
        inertia=[0.4 * payload_kg * r * r] * 3,
        explicitinertial=True,
    )
    pl.add_geom(
        name="payload",
        type=mj.mjtGeom.mjGEOM_SPHERE,
        size=[r, 0.0, 0.0],
        rgba=(0.9, 0.7, 0.1, 1.0),
        contype=1,
        conaffinity=0,
        group=ARM_GROUP,
    )
