"""The PUMA 560's analytic inverse kinematics with its matrix products in a fixed order.

The toolbox's ``Puma560.ikine_a`` (Paul and Zhang's closed form) solves the first three joints
from the wrist centre with scalar trigonometry, then the wrist from the rotation
``R = Td4^-1 T13^-1 T Tt^-1`` as ZYZ Euler angles. Those 4 x 4 products go through numpy's ``@``
to BLAS, whose result differs in the last bits from one OpenBLAS kernel (one CPU) to the next
(issue 20). :func:`ikine_a_fixed` takes the toolbox's first three joints (BLAS-free) and solves
the wrist again with the same formula, its products summed in a written-out order
(:func:`matmul4`); the toolbox's ``tr2eul`` then reads the angles. ``tests/test_robot_eights.py``
checks it against the toolbox's ``ikine_a`` within 1e-12 rad.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ikine_a_fixed", "matmul4", "rigid_inverse"]


def matmul4(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A @ B for 4 x 4 (or 3 x 3) matrices, each entry summed left to right, without BLAS.

    Parameters
    ----------
    A, B : ndarray, shape (n, n)

    Returns
    -------
    ndarray, shape (n, n)
        ``C[i, j] = ((A[i, 0] B[0, j] + A[i, 1] B[1, j]) + A[i, 2] B[2, j]) + ...``
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = A[:, 0:1] * B[0:1, :]
    for k in range(1, A.shape[1]):
        C = C + A[:, k : k + 1] * B[k : k + 1, :]
    return C


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """The inverse of a homogeneous transform, [R^T, -R^T t; 0, 1], shape (4, 4)."""
    T = np.asarray(T, dtype=float)
    Rt = T[:3, :3].T
    out = np.eye(4)
    out[:3, :3] = Rt
    t = T[:3, 3]
    out[:3, 3] = -(((Rt[:, 0] * t[0]) + Rt[:, 1] * t[1]) + Rt[:, 2] * t[2])
    return out


def ikine_a_fixed(robot: Any, poses: np.ndarray, config: str) -> Any:
    """``robot.ikine_a(poses, config)`` with the wrist solved in a fixed summation order.

    Parameters
    ----------
    robot : roboticstoolbox Puma560
        Base and tool transforms must be the identity (the toolbox's default).
    poses : ndarray, shape (n_poses, 4, 4)
        Tool poses in the base frame.
    config : str
        The toolbox's configuration string (``"ruf"``: right arm, elbow up, wrist flipped).

    Returns
    -------
    IKSolution
        The toolbox's solution object with ``q`` (n_poses, 6) replaced, radians.
    """
    from spatialmath.base import tr2eul

    poses = np.asarray(poses, dtype=float).reshape(-1, 4, 4)
    if not (np.array_equal(robot.base.A, np.eye(4)) and np.array_equal(robot.tool.A, np.eye(4))):
        raise ValueError("ikine_a_fixed: robot must have the identity base and tool transforms")
    sol = robot.ikine_a(poses, config=config)
    if not sol.success:
        return sol
    q = np.array(sol.q, dtype=float).reshape(len(poses), robot.n)
    links = robot.links
    Td4_inv = np.eye(4)
    Td4_inv[2, 3] = -links[3].d
    ca, sa = np.cos(links[5].alpha), np.sin(links[5].alpha)
    Tt = np.array(
        [[1.0, 0.0, 0.0, links[5].a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, links[5].d], [0, 0, 0, 1]]
    )
    Tt_inv = rigid_inverse(Tt)
    offset = np.asarray(robot.offset, dtype=float)
    for k, T in enumerate(poses):
        theta = q[k, :3] + offset[:3]  # the toolbox subtracted the offsets at the end
        T13 = np.asarray(links[0].A(theta[0]).A, dtype=float)
        for j in (1, 2):
            T13 = matmul4(T13, np.asarray(links[j].A(theta[j]).A, dtype=float))
        R = matmul4(matmul4(matmul4(Td4_inv, rigid_inverse(T13)), T), Tt_inv)
        eul = tr2eul(R[:3, :3], flip="f" in config)
        qk = np.r_[theta, eul]
        if links[3].alpha > 0:
            qk[4] = -qk[4]
        q[k] = qk - offset
    sol.q = q if len(q) > 1 else q[0]
    return sol
