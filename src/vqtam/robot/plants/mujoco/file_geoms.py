r"""The collision geometry of an MJCF arm, from the file's own collision geoms.

:func:`mjcf_geometry` gives the toolbox model of an MJCF file
(:func:`~vqtam.robot.plants.mujoco.file_robot.mjcf_robot`) the same
:class:`~vqtam.robot.plants.file_geometry.FileGeometry` a URDF's gets from its ``<collision>``
elements, read from MuJoCo's compiled model (sizes, placements and mesh vertices as MuJoCo
computed them: ``fromto``, defaults classes, ``euler``/``axisangle`` and mesh ``scale``
applied, meshes re-centred as MuJoCo re-centres them):

- **which geoms**: the ones the file lets collide: ``contype`` or ``conaffinity`` not 0, or
  named in an explicit ``<pair>`` (MuJoCo Menagerie's collision class; its visual class, 0 and
  0, is drawn only). A plane or height field of the world body is the ground, not the arm; on
  a moving body it is refused;
- **where**: each geom is fixed in the body link of its body
  (:mod:`~vqtam.robot.plants.mujoco.file_robot`), or of its nearest jointed ancestor when its
  body has no joint (the world's link for the base);
- **covered how**: a ``sphere`` is a capsule of length 0, a ``capsule`` itself, a ``cylinder``
  the capsule on its axis of its radius (it contains the cylinder), a ``box`` and an
  ``ellipsoid`` the capsule of the box's corners (:func:`~vqtam.robot.plants.arm_geometry.
  fit_capsule`: it contains the box, hence the ellipsoid), a ``mesh`` the capsules of its
  triangles (:func:`~vqtam.robot.plants.arm_geometry.mesh_capsules`: their union contains the
  mesh). The triangles of boxes and meshes are kept (``meshes``) for the brute-force tests;
- **a jointed body without collision geoms** (its own or of the fixed bodies folded into it)
  gets a skeleton capsule of radius :data:`~vqtam.robot.plants.arm_geometry.SKELETON_RADIUS`
  to the next joint's anchor, and a ``UserWarning`` names it (``source="file+skeleton"``).

Self-collision pairs and the sweep's reach R_j are those of the URDF path
(:func:`~vqtam.robot.plants.file_geometry.assemble`). What it does not cover: MuJoCo collides a
mesh as its convex hull; the capsules cover the mesh's triangles, not the hull.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..arm_geometry import fit_capsule, mesh_capsules
from ..file_geometry import FileGeometry, _box, assemble
from .body_tree import chain_bodies, owner, reference_frames

__all__ = ["collision_geoms", "mjcf_geometry"]

_KINDS = ("SPHERE", "CAPSULE", "CYLINDER", "BOX", "ELLIPSOID", "MESH")


def collision_geoms(model: Any) -> list[int]:
    """Geom ids of ``model`` the file lets collide (module docstring), the ground left out."""
    import mujoco

    paired = set(np.asarray(model.pair_geom1).tolist()) | set(
        np.asarray(model.pair_geom2).tolist()
    )
    ground = (int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_HFIELD))
    out = []
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g] or g in paired):
            continue
        if model.geom_bodyid[g] == 0 and int(model.geom_type[g]) in ground:
            continue
        out.append(g)
    return out


def _local_shape(model: Any, g: int, where: str):
    """(capsules [(p0, p1, r)], triangles or None) of geom ``g`` in the geom's own frame."""
    import mujoco

    t, size = int(model.geom_type[g]), np.asarray(model.geom_size[g], dtype=float)
    G = {k: int(getattr(mujoco.mjtGeom, f"mjGEOM_{k}")) for k in _KINDS}
    if t == G["SPHERE"]:
        return [(np.zeros(3), np.zeros(3), size[0])], None
    if t in (G["CAPSULE"], G["CYLINDER"]):
        return [(np.array([0, 0, -size[1]]), np.array([0, 0, size[1]]), size[0])], None
    if t in (G["BOX"], G["ELLIPSOID"]):
        tri = _box(2 * size)
        return [fit_capsule(tri.reshape(-1, 3))], (tri if t == G["BOX"] else None)
    if t == G["MESH"]:
        m = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
        f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
        verts = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=float)
        faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.int64)
        return None, verts[faces]
    kind = mujoco.mjtGeom(int(t)).name[7:].lower()
    raise ValueError(f"{where}: a {kind} geom on a moving body; the collision model covers "
                     "spheres, capsules, cylinders, boxes, ellipsoids and meshes")  # fmt: skip


def _geom_frame(model: Any, g: int) -> np.ndarray:
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(model.geom_quat[g], dtype=float))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R.reshape(3, 3), model.geom_pos[g]
    return T


def mjcf_geometry(robot: Any, model: Any, path) -> FileGeometry:
    """The collision geometry of the MJCF arm ``robot`` (its toolbox model,
    :func:`~vqtam.robot.plants.mujoco.file_robot.robot_from_model` of ``model``); see the module
    docstring.

    Parameters
    ----------
    robot : roboticstoolbox Robot
    model : mujoco.MjModel
        The file's compiled model, its bodies named as ``robot``'s body links.
    path : path-like
        The file (named in the messages).

    Warns
    -----
    UserWarning
        Naming the jointed bodies without collision geoms (skeleton capsules).

    Raises
    ------
    ValueError
        A plane or height field on a moving body (one line naming the geom).
    """
    import mujoco

    name = Path(path).name
    X = reference_frames(model)
    links = {lk.name: lk for lk in robot.links}

    def link_of(b: int):
        return links["world"] if b == 0 else links[model.body(b).name]

    shapes = []
    for g in collision_geoms(model):
        b = owner(model, int(model.geom_bodyid[g]))
        gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom {g}"
        where = f"{name}: geom {gname!r} of body {model.body(int(model.geom_bodyid[g])).name!r}"
        # the geom's frame in its link's: constant (no joint between them)
        T = np.linalg.solve(X[b], X[int(model.geom_bodyid[g])]) @ _geom_frame(model, g)
        caps, tri = _local_shape(model, g, where)
        if tri is not None:
            tri = tri @ T[:3, :3].T + T[:3, 3]
        if caps is None:
            caps = mesh_capsules(tri)
        else:
            caps = [(T[:3, :3] @ a + T[:3, 3], T[:3, :3] @ c + T[:3, 3], r) for a, c, r in caps]
        shapes.append((link_of(b), caps, tri))
    moving = [link_of(b) for b in chain_bodies(model, name)]
    return assemble(robot, name, shapes, moving=moving, what="collision geoms", stacklevel=5)
