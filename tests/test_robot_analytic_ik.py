"""The PUMA 560's analytic IK with fixed-order products against the toolbox's (issue 20)."""

import hashlib

import numpy as np
import pytest

pytest.importorskip("roboticstoolbox")
from spatialmath import SE3

from vqtam.robot.paths.analytic_ik import ikine_a_fixed, matmul4, rigid_inverse
from vqtam.robot.plants.kinematics import ee_pose, new_puma560, puma560


def _poses(n=200, seed=0):
    robot = puma560()
    R = ee_pose(robot.qn, robot)[:3, :3]
    pts = np.array([0.55, -0.15, 0.45]) + np.random.default_rng(seed).uniform(-0.15, 0.15, (n, 3))
    return np.array([SE3.Rt(R, p).A for p in pts])


@pytest.mark.parametrize("config", ["ruf", "lun", "rdn"])
def test_the_same_joints_as_the_toolboxs_ikine_a_within_1e_12(config):
    robot, poses = puma560(), _poses(100)
    want, got = robot.ikine_a(poses, config=config), ikine_a_fixed(robot, poses, config)
    assert got.success == want.success
    if want.success:
        assert np.abs(np.asarray(got.q) - np.asarray(want.q)).max() < 1e-12


def test_matmul4_and_rigid_inverse_are_the_products():
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(2, 4, 4))
    assert np.allclose(matmul4(A, B), A @ B, rtol=0, atol=1e-14)
    T = puma560().fkine(puma560().qn).A
    assert np.allclose(matmul4(rigid_inverse(T), T), np.eye(4), rtol=0, atol=1e-15)


def test_ee_pose_is_the_toolboxs_fkine():
    robot = puma560()
    for q in np.random.default_rng(2).uniform(-2, 2, (20, 6)):
        assert np.allclose(ee_pose(q, robot), robot.fkine(q).A, rtol=0, atol=1e-14)


def test_a_base_transform_is_refused():
    robot = new_puma560()
    robot.base = SE3(0.1, 0, 0)
    with pytest.raises(ValueError, match="identity base"):
        ikine_a_fixed(robot, _poses(2), "ruf")


@pytest.mark.blas
def test_the_bits_are_the_same_under_every_blas_kernel():
    q = np.asarray(ikine_a_fixed(puma560(), _poses(), "ruf").q)
    assert hashlib.sha256(q.tobytes()).hexdigest()[:16] == DIGEST


DIGEST = "ebb3bf8abf8c7903"  # the same under every OpenBLAS kernel
