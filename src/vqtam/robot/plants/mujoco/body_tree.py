"""The body tree of a compiled MJCF model: its reference frames and its chain of hinges.

Shared by the toolbox model of an MJCF arm (:mod:`vqtam.robot.plants.mujoco.file_robot`) and
its collision geometry (:mod:`vqtam.robot.plants.mujoco.file_geoms`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["chain_bodies", "jointed_ancestor", "owner", "pose", "reference_frames"]


def pose(pos, R) -> np.ndarray:
    """The 4x4 transform of a position (3,) and a rotation (3, 3)."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, pos
    return T


def reference_frames(model: Any) -> np.ndarray:
    """Every body's world frame (nbody, 4, 4) at ``qpos0`` (MuJoCo's ``mj_kinematics``)."""
    import mujoco

    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    mujoco.mj_kinematics(model, data)
    return np.array([pose(data.xpos[b], data.xmat[b].reshape(3, 3)) for b in range(model.nbody)])


def chain_bodies(model: Any, where: str) -> list[int]:
    """The jointed bodies of ``model`` in joint order (body ids), checked to be a serial chain
    of hinges (module docstring; ``ValueError`` names the joint or body)."""
    import mujoco

    bodies = []
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint {j + 1}"
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            kind = mujoco.mjtJoint(int(model.jnt_type[j])).name[6:].lower()
            raise ValueError(
                f"{where}: joint {name!r} is a {kind} joint; the toolbox model of an MJCF arm "
                "is a serial chain of hinges"
            )
        b = int(model.jnt_bodyid[j])
        if model.body_jntnum[b] != 1:
            raise ValueError(f"{where}: body of joint {name!r} has {model.body_jntnum[b]} joints")
        if bodies and jointed_ancestor(model, b) != bodies[-1]:
            raise ValueError(
                f"{where}: joint {name!r} does not follow the joint before it in the body tree "
                "(the toolbox model of an MJCF arm is a serial chain, in joint order)"
            )
        bodies.append(b)
    if not bodies:
        raise ValueError(f"{where}: the file has no joints")
    return bodies


def jointed_ancestor(model: Any, b: int) -> int:
    """The nearest strict ancestor of body ``b`` that has a joint (0: the world)."""
    p = int(model.body_parentid[b])
    while p != 0 and model.body_jntnum[p] == 0:
        p = int(model.body_parentid[p])
    return p


def owner(model: Any, b: int) -> int:
    """The body whose toolbox link body ``b``'s geoms belong to: itself if it has a joint,
    else its nearest jointed ancestor (0: the world)."""
    return b if b == 0 or model.body_jntnum[b] else jointed_ancestor(model, b)
