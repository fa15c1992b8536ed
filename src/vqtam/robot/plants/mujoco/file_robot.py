r"""The toolbox model of an MJCF arm, built from the file's body tree.

A URDF arm gets its toolbox model from the toolbox's URDF reader
(:func:`~vqtam.robot.plants.mujoco.packages.toolbox_robot`); an MJCF file has no such reader,
so :func:`mjcf_robot` builds the equivalent ``roboticstoolbox.Robot`` (links of elementary
transforms, ``ET``) from MuJoCo's compiled model, and everything a URDF's model feeds works on
it unchanged: the supervisor's collision checks (with the file's own collision geoms,
:mod:`vqtam.robot.plants.mujoco.file_geoms`), the log's end-effector path, the figures and
``vqtam plot``.

**The chain.** MuJoCo places a body with one hinge (``jnt_pos`` p, unit ``jnt_axis`` a in the
body's frame, reference angle ``qpos0``) at

.. math:: X_b(q) = X_{A}\, C_b\, \mathrm{Tr}(p)\, \mathrm{Rot}(a, q - q_0)\, \mathrm{Tr}(-p),

with :math:`X_A` its nearest jointed ancestor's frame (the world for the first) and
:math:`C_b` the constant pose of b in A at ``qpos0`` (the fixed bodies between them folded in).
With :math:`R_a` a rotation taking z to a, :math:`\mathrm{Rot}(a, t) = R_a R_z(t) R_a^T`, so
each jointed body becomes two toolbox links:

- a **joint link** (named after the joint): ``SE3(C_b Tr(p) R_a Rz(-q0)) * Rz(q)``, its origin
  on the joint's axis and its z the axis (what the sweep bound of
  :class:`~vqtam.robot.plants.file_geometry.FileGeometry` assumes of a joint's link);
- a fixed **body link** (named after the body): ``SE3(R_a^T Tr(-p))``, whose frame is MuJoCo's
  body frame at every q (tested against ``mj_kinematics``); the capsules are fixed in it.

The world is the root link (``"world"``, frame 1 of ``fkine_all``); the end effector is the last
jointed body's frame. Bodies without joints are not links: their geoms belong to the nearest
jointed ancestor (or the world). Refused (``ValueError``, one line): a joint that is not a
hinge (a ``slide`` is prismatic, a ``ball``/``free`` joint is no arm joint), a body with two
joints, jointed bodies that branch (a tree, not a chain) or whose order differs from the
joints' (the plant's joint order).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .body_tree import chain_bodies, jointed_ancestor, pose, reference_frames

__all__ = ["file_robot", "mjcf_robot", "name_bodies", "robot_from_model"]


def name_bodies(spec: Any) -> None:
    """Name every unnamed body of ``spec`` ``body{i}`` (i its id; ``spec.bodies`` starts with
    the world), so the toolbox model's links and the MuJoCo scene's bodies share names."""
    for i, b in enumerate(spec.bodies):
        if not b.name:
            b.name = f"body{i}"


def _z_to(a: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose third column is the unit vector ``a``."""
    z = np.asarray(a, dtype=float) / np.linalg.norm(a)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def robot_from_model(model: Any, name: str, where: str = "MJCF") -> Any:
    """The toolbox ``Robot`` of a compiled MJCF arm (see the module docstring).

    Parameters
    ----------
    model : mujoco.MjModel
        Its bodies named (:func:`name_bodies`).
    name : str
        The model's name.
    where : str
        The file, named in the messages.
    """
    import mujoco
    from roboticstoolbox import ET, Link, Robot

    bodies = chain_bodies(model, where)
    X = reference_frames(model)
    world = Link(ET.SE3(np.eye(4)), name="world")
    links, by_body = [world], {0: world}
    body_names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies}
    for j, b in enumerate(bodies):
        a = jointed_ancestor(model, b)
        C = np.linalg.solve(X[a], X[b])
        p, Ra = np.asarray(model.jnt_pos[j], dtype=float), _z_to(model.jnt_axis[j])
        q0 = float(model.qpos0[model.jnt_qposadr[j]])
        Rz0 = pose(np.zeros(3), [[np.cos(q0), np.sin(q0), 0], [-np.sin(q0), np.cos(q0), 0],
                                  [0, 0, 1]])  # fmt: skip
        before = C @ pose(p, np.eye(3)) @ pose(np.zeros(3), Ra) @ Rz0
        after = pose(-Ra.T @ p, Ra.T)  # R_a^T Tr(-p)
        jname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j + 1}"
        if jname in body_names or jname == "world":
            jname += "_axis"
        lo, hi = model.jnt_range[j]
        joint = Link(ET.SE3(before) * ET.Rz(), name=jname, parent=by_body[a], qlim=[lo, hi])
        body = Link(
            ET.SE3(after),
            name=mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b),
            parent=joint,
        )
        links += [joint, body]
        by_body[b] = body
    return Robot(links, name=name)


@functools.lru_cache(maxsize=8)
def _compiled(path: str, mtime: int, package_path: tuple) -> tuple[Any, str]:
    from .model import load_model_file

    spec = load_model_file(path, package_path)
    name_bodies(spec)
    return spec.compile(), str(spec.modelname or Path(path).stem)


def compiled_model(path, package_path: Sequence = ()) -> tuple[Any, str]:
    """(compiled ``MjModel`` with its bodies named, model name) of an MJCF file, cached per
    file and modification time."""
    p = Path(path).resolve()
    return _compiled(str(p), p.stat().st_mtime_ns, tuple(str(r) for r in package_path))


def mjcf_robot(path, package_path: Sequence = ()) -> Any:
    """The toolbox model of an MJCF file's arm (module docstring); its collision geometry
    (:func:`~vqtam.robot.plants.arm_geometry.arm_geometry`) is the file's own collision geoms
    (:func:`~vqtam.robot.plants.mujoco.file_geoms.mjcf_geometry`).

    Raises
    ------
    ValueError
        The file's joints are no serial chain of hinges (one line naming the joint).
    """
    model, name = compiled_model(path, package_path)
    robot = robot_from_model(model, name, Path(path).name)
    robot._vqtam_file = str(Path(path).resolve())
    pp = tuple(str(r) for r in package_path)
    robot._vqtam_geometry = functools.partial(_geometry, str(path), pp)  # picklable
    return robot


def _geometry(path: str, package_path: tuple, robot: Any) -> Any:
    """The file's collision geometry, computed once per file and modification time (every
    toolbox model of one file numbers its links alike)."""
    from .file_geoms import mjcf_geometry

    p = Path(path).resolve()
    key = (str(p), p.stat().st_mtime_ns, package_path)
    if key not in _GEOMETRY:
        if len(_GEOMETRY) >= 8:
            _GEOMETRY.pop(next(iter(_GEOMETRY)))
        model, _ = compiled_model(path, package_path)
        _GEOMETRY[key] = mjcf_geometry(robot, model, path)
    return _GEOMETRY[key]


_GEOMETRY: dict[tuple, Any] = {}


def file_robot(path, package_path: Sequence = ()) -> Any:
    """The toolbox model of a URDF (:func:`~vqtam.robot.plants.mujoco.packages.toolbox_robot`)
    or MJCF (:func:`mjcf_robot`) arm file."""
    if Path(path).suffix.lower() == ".urdf":
        from .packages import toolbox_robot

        return toolbox_robot(path, package_path)
    return mjcf_robot(path, package_path)
