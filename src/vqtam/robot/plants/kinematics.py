"""The PUMA 560 model of roboticstoolbox-python and forward kinematics on it.

Everything geometric in :mod:`vqtam.robot` comes from the toolbox's
``roboticstoolbox.models.DH.Puma560`` (Corke and Armstrong's standard-DH parameters, joint
limits and dynamics), never from hand-written kinematics. The toolbox costs about 1.7 s to
import, so it is imported here, on first use, and nowhere at module level.

Units: radians for joints, metres for positions, the robot's base frame (x forward, z up, the
base on the floor at z = 0, the shoulder 0.672 m above it).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

__all__ = ["arm_points", "ee_pose", "ee_positions", "frame_origins", "new_puma560", "puma560"]


def new_puma560() -> Any:
    """A fresh ``roboticstoolbox.models.DH.Puma560`` instance (safe to modify)."""
    from ..._extras import require

    require("robot", "the simulated PUMA 560 of vqtam.robot")
    from roboticstoolbox.models.DH import Puma560

    return Puma560()


@functools.lru_cache(maxsize=1)
def puma560() -> Any:
    """The shared nominal PUMA 560 of the toolbox (read-only use; copy it before changing it)."""
    return new_puma560()


@functools.lru_cache(maxsize=8)
def _ets(robot: Any) -> Any:
    return robot.ets()


@functools.lru_cache(maxsize=8)
def _has_tool(robot: Any) -> bool:
    """Whether the model's tool point lies off its last link frame (a tool transform)."""
    tool = getattr(robot, "tool", None)
    try:
        return tool is not None and not np.allclose(np.asarray(tool.A), np.eye(4))
    except (AttributeError, TypeError, ValueError):
        return True


def ee_positions(q, robot: Any = None) -> np.ndarray:
    """End-effector positions by the toolbox's forward kinematics.

    Parameters
    ----------
    q : array_like, shape (n_joints,) or (n_states, n_joints)
        Joint angles, radians.
    robot : toolbox robot, optional
        Default: the PUMA 560 (:func:`puma560`).

    Returns
    -------
    ndarray, shape (3,) or (n_states, 3)
        Position of the end-effector frame in the base frame, metres. Rows with non-finite
        joints give NaN.
    """
    robot = puma560() if robot is None else robot
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qs = np.atleast_2d(q)
    ets = _ets(robot)
    out = np.full((len(qs), 3), np.nan)
    for k, row in enumerate(qs):
        if np.all(np.isfinite(row)):
            out[k] = ets.eval(row)[:3, 3]
    return out[0] if single else out


def ee_pose(q, robot: Any = None) -> np.ndarray:
    """The end-effector pose by the toolbox's compiled ETS evaluation (no BLAS).

    The toolbox's ``fkine`` of a DH robot multiplies the link transforms with numpy's ``@``,
    whose last bits depend on the CPU's BLAS kernel; ``ets().eval`` is its C code, the same on
    every machine (it agrees with ``fkine`` within 1e-15).

    Parameters
    ----------
    q : array_like, shape (n_joints,)
        Joint angles, radians.
    robot : toolbox robot, optional
        Default: the PUMA 560.

    Returns
    -------
    ndarray, shape (4, 4)
        Homogeneous transform of the end-effector frame in the base frame, metres.
    """
    robot = puma560() if robot is None else robot
    return np.array(_ets(robot).eval(np.asarray(q, dtype=float)), dtype=float)


def frame_origins(q, robot: Any = None) -> np.ndarray:
    """Origins of the base frame and of every link frame, by the toolbox's ``fkine_all``.

    Parameters
    ----------
    q : array_like, shape (n_joints,)
        Joint angles, radians.
    robot : toolbox robot, optional
        Default: the PUMA 560.

    Returns
    -------
    ndarray, shape (n_joints + 1, 3)
        Row 0 is the base, row j the origin of link frame {j}; metres.
    """
    robot = puma560() if robot is None else robot
    return np.asarray(robot.fkine_all(np.asarray(q, dtype=float)).t, dtype=float)


def arm_points(q, robot: Any = None, samples_per_link: int = 4) -> tuple[np.ndarray, list[str]]:
    """Points along the arm, from the shoulder to the tool, for collision tests.

    The arm is taken as the polyline through the link-frame origins from frame {1} (the
    shoulder, on top of the fixed pedestal) to the last frame, then to the tool point of
    ``fkine`` when the model has a tool offset (the Panda's hand; the PUMA's and the UR's tool
    point is the last frame). In standard DH the segment from origin {j-1} to origin {j} lies
    on link j; coincident origins (the PUMA's spherical wrist) are merged. Each segment is
    sampled at ``samples_per_link`` evenly spaced points, its end included.

    Parameters
    ----------
    q : array_like, shape (n_joints,)
    robot : toolbox robot, optional
    samples_per_link : int, default=4

    Returns
    -------
    points : ndarray, shape (n_points, 3)
        Metres, base frame; the last row is the tool point.
    labels : list of str, length n_points
        ``"link j"`` for each point, ``"tool"`` for the last.
    """
    origins = frame_origins(q, robot)
    n = len(origins) - 1
    pts = [origins[1][None, :]]
    labels = ["link 1"]
    prev = origins[1]
    s = np.linspace(0.0, 1.0, samples_per_link + 1)[1:, None]
    for j in range(2, n + 1):
        cur = origins[j]
        if np.linalg.norm(cur - prev) < 1e-9:
            continue
        pts.append(prev + s * (cur - prev))
        labels.extend([f"link {j}"] * samples_per_link)
        prev = cur
    if _has_tool(robot if robot is not None else puma560()):
        tool = ee_positions(q, robot)  # fkine includes the model's tool transform, fkine_all not
        if np.linalg.norm(tool - prev) >= 1e-9:  # the Panda's hand: one more sampled link
            pts.append(prev + s * (tool - prev))
            labels.extend(["tool"] * samples_per_link)
    labels[-1] = "tool"
    return np.vstack(pts), labels
