"""Forward kinematics helpers on the toolbox's PUMA 560."""

import itertools

import numpy as np

from vqtam.robot import arm_points, ee_positions, frame_origins, puma560


def test_ee_positions_equal_the_toolbox_fkine():
    robot = puma560()
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, (5, 6))
    expected = np.array([robot.fkine(row).t for row in q])
    assert np.allclose(ee_positions(q), expected, atol=1e-12)
    assert np.allclose(ee_positions(q[0]), expected[0], atol=1e-12)
    q[2, 3] = np.nan
    assert np.all(np.isnan(ee_positions(q)[2])) and np.all(np.isfinite(ee_positions(q)[3]))


def test_frame_origins_and_arm_points():
    robot = puma560()
    q = np.array(robot.qn)
    origins = frame_origins(q)
    assert np.allclose(origins, robot.fkine_all(q).t)
    pts, labels = arm_points(q, samples_per_link=4)
    assert np.allclose(pts[-1], ee_positions(q)) and labels[-1] == "tool"
    assert np.allclose(pts[0], origins[1]) and labels[0] == "link 1"
    assert len(pts) == len(labels) == 1 + 3 * 4  # shoulder, 3 distinct links to the wrist
    # every point lies on the polyline of the link origins
    seg = origins[1:5]
    for p in pts:
        d = min(
            np.linalg.norm(
                p - (a + np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1) * (b - a))
            )
            for a, b in itertools.pairwise(seg)
        )
        assert d < 1e-12


def test_arm_points_reach_the_tool_of_an_arm_with_a_tool_offset():
    from vqtam.robot import resolve_arm
    from vqtam.robot.plants.arms import nominal_pose

    panda = resolve_arm("Panda")
    q = nominal_pose(panda)
    pts, labels = arm_points(q, panda)
    assert np.allclose(pts[-1], ee_positions(q, panda)) and labels[-1] == "tool"
    flange = frame_origins(q, panda)[-1]
    assert np.linalg.norm(flange - ee_positions(q, panda)) > 0.1  # the hand hangs below
    assert labels.count("tool") == 4  # the hand is one more sampled segment
