r"""The collision geometry of a ``--robot-file`` arm, from the file's own ``<collision>`` geoms.

:func:`urdf_geometry` gives a URDF arm (its toolbox model from
:func:`vqtam.robot.plants.mujoco.packages.toolbox_robot`) the same
:class:`~vqtam.robot.plants.arm_geometry.ArmGeometry` the toolbox arms get from their meshes, so
the supervisor (:mod:`vqtam.robot.safety.arm_collision`) and the MuJoCo scene
(:func:`vqtam.robot.plants.mujoco.puma.plant_from_file`) check the file's arm as it is drawn in
the file:

- **what is read**: every ``<collision>`` of every ``<link>``, placed by its ``<origin>``
  (``xyz``, ``rpy``) in the link's frame: a ``box`` (the capsules of its 8 corners' cover), a
  ``cylinder`` (the capsule on its axis, of its radius: it contains the cylinder), a
  ``sphere`` (a capsule of length 0), a ``capsule`` (itself), a ``mesh`` (STL, binary or
  ASCII; Wavefront OBJ; COLLADA DAE, its triangles and ``<unit meter>``; with the URDF's
  ``scale``), covered as the toolbox arms' meshes are
  (:func:`~vqtam.robot.plants.arm_geometry.mesh_capsules`: the union of the capsules contains
  the mesh). ``<visual>`` geoms are not read: the file's collision geometry is what the file
  says collides;
- **a link without collision geometry**: a link that moves (it carries a joint) and has no
  ``<collision>`` gets a skeleton capsule of radius
  :data:`~vqtam.robot.plants.arm_geometry.SKELETON_RADIUS` from its origin to each child's
  origin (a ball at its origin if it has no child), and a ``UserWarning`` names the link: that
  capsule is an assumption about its shape. Fixed frames without geometry (``tool0``) add
  nothing;
- **self-collision**: as for the toolbox arms, capsules of links two or more joints apart in
  the chain, except pairs closer than 5 cm at the arm's working or zero pose;
- **the sweep bound**: :meth:`FileGeometry.reach` walks the URDF's tree (the toolbox's
  ``fkine_all`` frames are its links, ``link.number``): the joint's axis passes through its
  link's origin, and the distances between a link's origin and its children's are constants.

An MJCF file's arm gets its geometry from its compiled model instead
(:mod:`vqtam.robot.plants.mujoco.file_geoms`), assembled here (:func:`assemble`). What it does
not cover: a prismatic joint (refused: the sweep bound needs revolute joints).
"""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .arm_geometry import SKELETON_RADIUS, ArmGeometry, fit_capsule, mesh_capsules, self_pairs
from .file_meshes import read_dae, read_mesh, read_obj  # noqa: F401 (their old home)

__all__ = ["FileGeometry", "assemble", "read_mesh", "urdf_geometry"]


@dataclass(frozen=True)
class FileGeometry(ArmGeometry):
    """An :class:`~vqtam.robot.plants.arm_geometry.ArmGeometry` of a URDF or MJCF file's arm.

    Attributes (beyond ArmGeometry's)
    ---------------------------------
    link_names : tuple of str
        The link (URDF) or body (MJCF) each capsule is fixed to (``frame``: its
        ``fkine_all`` index).
    skeleton_links : tuple of str
        Moving links without collision geometry (they got skeleton capsules).
    reach_ : ndarray, shape (n_joints,)
        R_j of :meth:`reach`, metres.

    ``frame`` and the keys of ``meshes`` (the collision triangles of the meshes and boxes, in
    that frame) are ``fkine_all`` indices (``link.number``); ``link`` counts the joints between
    the base and the capsule's link (0: fixed to the base), which is what "adjacent" means for
    the self-collision pairs.
    """

    link_names: tuple = ()
    skeleton_links: tuple = ()
    reach_: np.ndarray = None  # type: ignore[assignment]

    def reach(self, robot: Any = None) -> np.ndarray:
        """R_j, metres (n_joints,): no capsule point beyond joint j is farther than R_j
        from joint j's axis (computed from the URDF's tree, see the module docstring)."""
        return self.reach_


# ---------------------------------------------------------------------- URDF geoms
def _origin(el: ET.Element | None) -> np.ndarray:
    """The 4x4 transform of a URDF ``<origin xyz rpy>`` (fixed-axis roll, pitch, yaw)."""
    T = np.eye(4)
    if el is None:
        return T
    xyz = np.array(el.get("xyz", "0 0 0").split(), dtype=float)
    r, p, y = np.array(el.get("rpy", "0 0 0").split(), dtype=float)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def _box(size: np.ndarray) -> np.ndarray:
    """The 12 triangles of a box of edge lengths ``size`` (3,) centred at the origin."""
    h = np.asarray(size, dtype=float) / 2
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    first = [c[[a, b, d]] for a, b, _, d in quads]
    return np.array(first + [c[[b, cc, d]] for _, b, cc, d in quads])


def _shape(geometry: ET.Element, T: np.ndarray, where: str):
    """(capsules [(p0, p1, r)] in the link frame, triangles or None) of one URDF geometry."""
    kind = next(iter(geometry), None)
    if kind is None:
        raise ValueError(f"{where}: <geometry> is empty")
    tag = kind.tag

    def placed(p):
        return T[:3, :3] @ np.asarray(p, dtype=float) + T[:3, 3]

    if tag in ("cylinder", "capsule"):
        r, length = float(kind.get("radius")), float(kind.get("length"))
        return [(placed([0, 0, -length / 2]), placed([0, 0, length / 2]), r)], None
    if tag == "sphere":
        c = placed([0.0, 0.0, 0.0])
        return [(c, c.copy(), float(kind.get("radius")))], None
    if tag == "box":
        tri = _box(np.array(kind.get("size").split(), dtype=float))
    elif tag == "mesh":
        tri = read_mesh(kind.get("filename"))
        scale = np.array((kind.get("scale") or "1 1 1").split(), dtype=float)
        tri = tri * scale
    else:
        raise ValueError(f"{where}: unknown geometry <{tag}>")
    tri = tri @ T[:3, :3].T + T[:3, 3]
    if tag == "box":
        return [fit_capsule(tri.reshape(-1, 3))], tri
    return mesh_capsules(tri), tri


def urdf_collisions(text: str, name: str = "URDF") -> dict[str, list]:
    """link name -> [(capsules, triangles or None)] of the ``<collision>`` geoms of a URDF
    text whose mesh paths are files (``package://`` resolved)."""
    root = ET.fromstring(text)
    out: dict[str, list] = {}
    for link in root.iter("link"):
        lname = link.get("name", "")
        shapes = []
        for k, col in enumerate(link.findall("collision")):
            geometry = col.find("geometry")
            if geometry is None:
                continue
            where = f"{name}: link {lname!r}, collision {k + 1}"
            shapes.append(_shape(geometry, _origin(col.find("origin")), where))
        out[lname] = shapes
    return out


# ---------------------------------------------------------------------- the arm
def _pose(robot: Any, q: np.ndarray) -> np.ndarray:
    return np.asarray(robot.fkine_all(np.asarray(q, dtype=float)).A, dtype=float)


def _chain_index(robot: Any) -> dict[int, int]:
    """link.number -> joints between the base and the link (0: fixed to the base)."""
    out = {}
    for lk in robot.links:
        k, p = 0, lk
        while p is not None:
            k += bool(p.isjoint)
            p = p.parent
        out[int(lk.number)] = k
    return out


def _reach(robot: Any, frame: np.ndarray, p0, p1, radius) -> np.ndarray:
    """R_j of :meth:`FileGeometry.reach` (the URDF tree walked from each capsule's link)."""
    F = _pose(robot, np.random.default_rng(0).uniform(-1.0, 1.0, int(robot.n)))
    by_number = {int(lk.number): lk for lk in robot.links}
    far = np.maximum(np.linalg.norm(p0, axis=1), np.linalg.norm(p1, axis=1)) + radius
    out = np.zeros(int(robot.n))
    for c, k in enumerate(frame):
        lk, path = by_number[int(k)], 0.0
        while lk is not None:
            if lk.isjoint:  # the joint's axis passes through this link's origin
                j = int(lk.jindex)
                out[j] = max(out[j], path + far[c])
            parent = lk.parent
            if parent is not None:
                a, b = F[int(parent.number)][:3, 3], F[int(lk.number)][:3, 3]
                path += float(np.linalg.norm(b - a))
            lk = parent
    return out


def _skeleton(robot: Any, lk: Any) -> list:
    """Skeleton capsules of a link without geometry: its origin to each child's origin."""
    F = _pose(robot, np.zeros(int(robot.n)))
    inv = np.linalg.inv(F[int(lk.number)])
    kids = [c for c in robot.links if c.parent is lk]
    o = np.zeros(3)
    caps = [(o, (inv @ F[int(c.number)])[:3, 3], SKELETON_RADIUS) for c in kids]
    return caps or [(o, o.copy(), SKELETON_RADIUS)]


def urdf_geometry(robot: Any, path, text: str) -> FileGeometry:
    """The collision geometry of the URDF arm ``robot`` read from ``path`` (cached per file,
    its modification time and text: a process computes a file's capsules once).

    Parameters
    ----------
    robot : roboticstoolbox Robot
        The file's toolbox model (its links carry the URDF's link names).
    path : path-like
        The URDF file (named in the messages).
    text : str
        Its text with the ``package://`` paths resolved
        (:func:`~vqtam.robot.plants.mujoco.packages.resolve_packages`); what
        :func:`~vqtam.robot.plants.mujoco.packages.toolbox_robot` hands to
        :func:`~vqtam.robot.plants.arm_geometry.arm_geometry` for its model.

    Warns
    -----
    UserWarning
        Once per file, naming the moving links without ``<collision>`` (skeleton capsules).

    Raises
    ------
    ValueError
        A prismatic joint; an unreadable mesh or geometry (one line naming the link).
    """
    p = Path(path).resolve()
    key = (str(p), p.stat().st_mtime_ns, text)
    if key not in _CACHE:  # one file, one tree: every toolbox model of it numbers it alike
        if len(_CACHE) >= 16:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _build(str(p), text, robot)
    return _CACHE[key]


_CACHE: dict[tuple, FileGeometry] = {}


def _build(path: str, text: str, robot: Any) -> FileGeometry:
    name = Path(path).name
    for lk in robot.links:
        if lk.isjoint and not lk.isrevolute:
            raise ValueError(
                f"{name}: joint of link {lk.name!r} is prismatic; the mesh collision model "
                "covers revolute arms"
            )
    shapes = urdf_collisions(text, name)
    found = []
    for lk in robot.links:
        found += [(lk, capsules, tri) for capsules, tri in shapes.get(lk.name, [])]
    return assemble(robot, name, found)


def assemble(
    robot: Any,
    name: str,
    shapes: list,
    moving: list | None = None,
    what: str = "<collision> geometry",
    stacklevel: int = 4,
) -> FileGeometry:
    """The :class:`FileGeometry` of ``robot`` from ``shapes``, ``[(toolbox link, capsules
    [(p0, p1, r)] in its frame, triangles or None)]``: a link of ``moving`` (default: the
    links that carry a joint) without any gets a skeleton capsule and a ``UserWarning`` names
    it (``name``: the file; ``what``: what the file lacks)."""
    chain = _chain_index(robot)
    caps, meshes, bare = [], {}, []
    have = {id(s[0]) for s in shapes}
    moving = [lk for lk in robot.links if lk.isjoint] if moving is None else moving
    for lk in moving:
        if id(lk) not in have:
            bare.append(lk.name)
            shapes = [*shapes, (lk, _skeleton(robot, lk), None)]
    order = {id(lk): i for i, lk in enumerate(robot.links)}
    for lk, capsules, tri in sorted(shapes, key=lambda s: order[id(s[0])]):
        k = int(lk.number)
        caps += [(chain[k], k, a, b, r, lk.name) for a, b, r in capsules]
        if tri is not None:
            meshes.setdefault(k, []).append(tri)
    if bare:
        warnings.warn(
            f"{name}: link(s) {', '.join(map(repr, bare))} have no {what}; "
            f"each gets a skeleton capsule of radius {SKELETON_RADIUS:g} m (an assumption "
            "about its shape, not its shape)",
            UserWarning,
            stacklevel=stacklevel,
        )
    link = np.array([c[0] for c in caps], dtype=np.int64)
    pairs = self_pairs(robot, caps)
    frame = np.array([c[1] for c in caps], dtype=np.int64)
    p0 = np.ascontiguousarray([c[2] for c in caps], dtype=float)
    p1 = np.ascontiguousarray([c[3] for c in caps], dtype=float)
    radius = np.array([c[4] for c in caps], dtype=float)
    return FileGeometry(
        name=str(getattr(robot, "name", name)),
        source="file" if not bare else "file+skeleton",
        frame=frame,
        p0=p0,
        p1=p1,
        radius=radius,
        link=link,
        labels=tuple(re.sub(r"\s+", " ", c[5]) for c in caps),
        pairs=np.array(pairs, dtype=np.int64).reshape(-1, 2),
        meshes={k: np.concatenate(v) for k, v in meshes.items()},
        link_names=tuple(c[5] for c in caps),
        skeleton_links=tuple(bare),
        reach_=_reach(robot, frame, p0, p1, radius),
    )
