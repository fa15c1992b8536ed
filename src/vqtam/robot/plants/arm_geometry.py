r"""The arm's collision geometry: capsules that cover the link meshes, one model for every plant.

Every check on the arm's shape (the supervisor's obstacle and self-collision rules,
:mod:`vqtam.robot.safety.arm_collision`; the MuJoCo scene's collision geoms,
:mod:`vqtam.robot.plants.mujoco.geoms`) uses the :class:`ArmGeometry` of :func:`arm_geometry`:

- **where the shapes come from**: the link meshes rtb-data ships with the toolbox's models, in
  the link frames of the model (the PUMA 560's ``meshes/UNIMATE/puma560/link{0..6}.stl``, link 0
  the pedestal and link 6 the wrist flange with its gripper; the Panda's
  ``meshes/FRANKA-EMIKA/Panda/link{0..7}.stl`` and its hand with the fingers both closed and
  fully open). An arm without meshes (the UR models: rtb-data has none) gets capsules of
  radius ``SKELETON_RADIUS`` around its DH skeleton, and is marked ``source="skeleton"``: that is
  an assumption about its shape, not its shape. The model of a ``--robot-file`` gets the
  file's own collision geometry instead (a URDF's ``<collision>`` geoms,
  :mod:`vqtam.robot.plants.file_geometry`; an MJCF's colliding geoms,
  :mod:`vqtam.robot.plants.mujoco.file_geoms`);
  The skeleton starts at the shoulder (frame 1), as the old point check did;
- **how they are covered**: a link's triangles (long ones split until no edge is longer than
  1/16 of the link) are cut into 1 to 4 slabs along the mesh's principal axis; each slab's
  convex hull (``scipy.spatial.ConvexHull``) gets the capsule of least volume that contains
  every hull vertex (axis along the slab's principal direction; radius the largest distance
  from it, or up to 1.5 times that with shorter ends). A capsule is convex, so it contains the
  hull and the slab's triangles: **the union of the capsules contains the mesh**, and a
  distance measured to the capsules is never larger than the distance to the mesh (tested
  against a brute-force point-to-triangle distance, ``tests/test_robot_geometry.py``). The number
  of slabs is the smallest within 8 % of the least total volume;
- **self-collision**: capsules of links that are not adjacent in the chain (the pedestal is
  link 0), except the pairs closer than 5 cm at the model's working pose or its zero pose
  (the wrist's links, built into each other: MoveIt's "always in collision" rule).

The meshes are read by :mod:`vqtam.robot.plants.arm_meshes`, covered by
:mod:`vqtam.robot.plants.capsule_fit`; this module builds the :class:`ArmGeometry` (the
skeleton capsules and the self-collision pairs included). The geometry is computed once per
arm and process (``functools.lru_cache``), from the
installed files only (nothing is downloaded).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from .arm_meshes import link_meshes
from .capsule_fit import fit_capsule, mesh_capsules

__all__ = [
    "SKELETON_RADIUS",
    "ArmGeometry",
    "arm_geometry",
    "fit_capsule",
    "mesh_capsules",
    "self_pairs",
]

#: Radius of the skeleton capsules of an arm without meshes, metres (an assumption).
SKELETON_RADIUS = 0.06

_NEAR = 0.05  # metres: pairs this close at a reference pose are built into each other


@dataclass(frozen=True)
class ArmGeometry:
    """Capsules of an arm, each fixed in one frame of the toolbox's ``fkine_all``.

    Attributes
    ----------
    name : str
        The arm's name.
    source : {"meshes", "skeleton"}
        Fitted to the link meshes, or around the skeleton (no meshes known).
    frame : ndarray of int, shape (n_caps,)
        The frame each capsule is fixed in: 0 the base, j link j's frame.
    p0, p1 : ndarray, shape (n_caps, 3)
        The segment's ends in that frame, metres.
    radius : ndarray, shape (n_caps,)
        Metres.
    link : ndarray of int, shape (n_caps,)
        The link a capsule belongs to (0: the fixed base, e.g. the pedestal).
    labels : tuple of str
        ``"link j"`` (``"pedestal"``, ``"link 6 (tool)"``), one per capsule.
    pairs : ndarray of int, shape (n_pairs, 2)
        Capsule pairs checked for self-collision.
    meshes : dict
        link -> triangles (m, 3, 3) in the link's frame, metres (what the capsules cover).
    """

    name: str
    source: str
    frame: np.ndarray
    p0: np.ndarray
    p1: np.ndarray
    radius: np.ndarray
    link: np.ndarray
    labels: tuple
    pairs: np.ndarray
    meshes: dict

    @property
    def n_capsules(self) -> int:
        return len(self.radius)

    def world(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment ends in the world, (n_caps, 3) each, for ``frames`` (n + 1, 4, 4)."""
        T = frames[self.frame]
        w0 = np.einsum("cij,cj->ci", T[:, :3, :3], self.p0) + T[:, :3, 3]
        w1 = np.einsum("cij,cj->ci", T[:, :3, :3], self.p1) + T[:, :3, 3]
        return w0, w1

    def reach(self, robot: Any) -> np.ndarray:
        r"""R_j, metres (n_joints,): no point of the capsules beyond joint j is farther than
        R_j from joint j's axis, at any configuration (the sweep bound of
        :mod:`vqtam.robot.safety.arm_collision`).

        A point p of a capsule of link k >= j is at most
        :math:`\sum_{i=m+1}^{k} |o_i - o_{i-1}| + |p - o_k|` from the origin :math:`o_m` of
        the frame m on joint j's axis (m = j - 1 in standard DH, j in modified DH): the
        distances between consecutive origins of revolute links are constants (measured at
        a random configuration), |p - o_k| is the capsule's farthest end plus its radius,
        and the distance to the axis is at most the distance to a point on it.
        """
        n = int(robot.n)
        frames = _fkine_frames(robot, _test_q(robot))
        hop = np.linalg.norm(np.diff(frames[:, :3, 3], axis=0), axis=1)  # hop[i]: o_i -> o_i+1
        far = np.maximum(np.linalg.norm(self.p0, axis=1), np.linalg.norm(self.p1, axis=1))
        far = far + self.radius
        mdh = bool(getattr(robot, "mdh", 0))
        out = np.zeros(n)
        for j in range(1, n + 1):
            m = j if mdh else j - 1
            for c in np.flatnonzero(self.link >= j):
                k = int(self.frame[c])
                out[j - 1] = max(out[j - 1], hop[m:k].sum() + far[c])
        return out


def _test_q(robot: Any) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform(-1.0, 1.0, int(robot.n))


def _fkine_frames(robot: Any, q: np.ndarray) -> np.ndarray:
    """The toolbox's frames at q: (n + 1, 4, 4), the base first."""
    return np.asarray(robot.fkine_all(np.asarray(q, dtype=float)).A, dtype=float)


def _skeleton_caps(robot: Any) -> list[tuple[int, int, np.ndarray, np.ndarray, float, str]]:
    """Capsules around the skeleton: the segment between consecutive origins, in the frame
    that keeps it rigid (link j's in standard DH, link j - 1's in modified DH)."""
    n = int(robot.n)
    F1 = _fkine_frames(robot, _test_q(robot))
    F2 = _fkine_frames(robot, _test_q(robot)[::-1] * 0.7)
    caps = []
    for j in range(2, n + 1):  # from the shoulder: o_0-o_1 is the column on the floor
        for k in (j, j - 1):  # the frame the segment o_{j-1}-o_j is fixed in
            a1 = np.linalg.solve(F1[k], np.append(F1[j - 1][:3, 3], 1.0))[:3]
            b1 = np.linalg.solve(F1[k], np.append(F1[j][:3, 3], 1.0))[:3]
            a2 = np.linalg.solve(F2[k], np.append(F2[j - 1][:3, 3], 1.0))[:3]
            b2 = np.linalg.solve(F2[k], np.append(F2[j][:3, 3], 1.0))[:3]
            if np.allclose(a1, a2, atol=1e-9) and np.allclose(b1, b2, atol=1e-9):
                caps.append((j, k, a1, b1, SKELETON_RADIUS, f"link {j}"))
                break
    tool = np.asarray(robot.tool.A, dtype=float)
    if not np.allclose(tool[:3, 3], 0.0):
        caps.append((n, n, np.zeros(3), tool[:3, 3], SKELETON_RADIUS, f"link {n} (tool)"))
    return caps


def _overlaps(geom_caps, frames) -> np.ndarray:
    from ..safety.capsule_kernels import segment_distance

    frame = np.array([c[1] for c in geom_caps])
    T = frames[frame]
    p0 = np.array([c[2] for c in geom_caps])
    p1 = np.array([c[3] for c in geom_caps])
    w0 = np.einsum("cij,cj->ci", T[:, :3, :3], p0) + T[:, :3, 3]
    w1 = np.einsum("cij,cj->ci", T[:, :3, :3], p1) + T[:, :3, 3]
    n = len(geom_caps)
    out = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for j in range(i + 1, n):
            d = segment_distance(w0[i], w1[i], w0[j], w1[j])
            out[i, j] = out[j, i] = d < geom_caps[i][4] + geom_caps[j][4] + _NEAR
    return out


def self_pairs(robot: Any, caps) -> list[tuple[int, int]]:
    """The capsule pairs checked for self-collision: on links at least two apart (adjacent
    links touch at their joint), and not already overlapping at the arm's nominal pose or at
    zero (capsules that cover one housing from two links).

    Parameters
    ----------
    robot : roboticstoolbox robot
    caps : list of tuple
        Capsules as ``(link, frame, p0, p1, radius, label)``.

    Returns
    -------
    list of (int, int)
        Index pairs ``i < j`` into ``caps``.
    """
    from .arms import nominal_pose

    link = np.array([c[0] for c in caps], dtype=np.int64)
    bad = np.zeros((len(caps), len(caps)), dtype=bool)
    for q in (nominal_pose(robot), np.zeros(int(robot.n))):
        bad |= _overlaps(caps, _fkine_frames(robot, q))
    return [
        (i, j)
        for i in range(len(caps))
        for j in range(i + 1, len(caps))
        if abs(int(link[i]) - int(link[j])) >= 2 and not bad[i, j]
    ]


@functools.lru_cache(maxsize=16)
def _cached(name: str, robot: Any) -> ArmGeometry:
    meshes = link_meshes(name)
    if meshes is not None:
        caps = [
            (link, link, a, b, r, label)
            for link, (tri, label) in sorted(meshes.items())
            for a, b, r in mesh_capsules(tri)
        ]
        source = "meshes"
        mesh_tri = {k: v[0] for k, v in meshes.items()}
    else:
        caps, source, mesh_tri = _skeleton_caps(robot), "skeleton", {}
    link = np.array([c[0] for c in caps], dtype=np.int64)
    pairs = self_pairs(robot, caps)
    return ArmGeometry(
        name=name,
        source=source,
        frame=np.array([c[1] for c in caps], dtype=np.int64),
        p0=np.ascontiguousarray([c[2] for c in caps], dtype=float),
        p1=np.ascontiguousarray([c[3] for c in caps], dtype=float),
        radius=np.array([c[4] for c in caps], dtype=float),
        link=link.astype(np.int64),
        labels=tuple(c[5] for c in caps),
        pairs=np.array(pairs, dtype=np.int64).reshape(-1, 2),
        meshes=mesh_tri,
    )


def arm_geometry(robot: Any) -> ArmGeometry:
    """The collision geometry of a toolbox arm (cached per arm; see the module docstring).

    Parameters
    ----------
    robot : toolbox robot or str
        A model or a name of :func:`vqtam.robot.plants.arms.resolve_arm`; its name selects the
        meshes (``Puma560``, ``Panda``); the model of a URDF file
        (:func:`~vqtam.robot.plants.mujoco.packages.toolbox_robot`) gets the file's own
        ``<collision>`` geoms (:func:`~vqtam.robot.plants.file_geometry.urdf_geometry`), the
        model of an MJCF file (:func:`~vqtam.robot.plants.mujoco.file_robot.mjcf_robot`) its
        colliding geoms; any other revolute arm gets skeleton capsules.

    Raises
    ------
    ValueError
        A prismatic joint (the sweep bound needs revolute joints; use
        ``Supervisor(geometry="skeleton")``).
    """
    from .arms import arm_name, resolve_arm

    robot = resolve_arm(robot)
    own = getattr(robot, "_vqtam_geometry", None)
    if own is not None:  # a URDF file's model: its own <collision> geoms (file_geometry)
        return own(robot)
    if not all(getattr(lk, "isrevolute", True) for lk in getattr(robot, "links", ())):
        raise ValueError(
            f"robot {arm_name(robot)!r} has a prismatic joint: the mesh collision model "
            "covers revolute arms; use Supervisor(geometry='skeleton')"
        )
    return _cached(arm_name(robot), robot)
