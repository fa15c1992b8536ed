"""The four figure-eights: FK, crossing, limits, size, dense versions, visit metrics."""

import numpy as np
import pytest

from vqtam.robot import EIGHT_NAMES, figure_eights, get_eight, puma560

EIGHTS = figure_eights()


@pytest.fixture(params=EIGHTS, ids=[e.name for e in EIGHTS])
def eight(request):
    return request.param


def test_four_eights_with_names_and_shapes():
    assert [e.name for e in EIGHTS] == list(EIGHT_NAMES)
    for e in EIGHTS:
        assert e.joints.shape == (9, 6)
        assert e.points.shape == (9, 3)
        assert get_eight(e.name) is e


def test_forward_kinematics_of_every_state_within_1e6_m(eight):
    robot = puma560()
    for q, p in zip(eight.joints, eight.points, strict=True):
        T = robot.fkine(q)  # the toolbox's own FK as the oracle
        assert np.abs(np.asarray(T.t) - p).max() < 1e-6
        assert np.allclose(np.asarray(T.R), eight.rotation, atol=1e-9)


def test_crossing_states_identical_and_closed(eight):
    q = eight.joints
    assert np.array_equal(q[0], q[4])  # the crossing, visited twice
    assert np.array_equal(q[0], q[8])  # closed: last = first
    assert np.array_equal(eight.points[0], eight.points[4])
    # the other states are all distinct
    distinct = q[list(eight.distinct_states)]
    d = np.linalg.norm(distinct[:, None] - distinct[None], axis=2)
    assert d[np.triu_indices(7, 1)].min() > np.deg2rad(5)


def test_every_state_within_the_joint_limits(eight):
    robot = puma560()
    lo, hi = robot.qlim
    for q in eight.joints:
        assert not any(robot.islimit(q))
        assert np.all(q >= lo + np.deg2rad(5)) and np.all(q <= hi - np.deg2rad(5))


def test_one_continuous_branch(eight):
    assert np.abs(np.diff(eight.joints, axis=0)).max() < np.deg2rad(60)
    assert eight.config == "ruf"


def test_crossing_ambiguity_is_real_in_joint_space(eight):
    # the two successors of the crossing are far apart: memory 1 cannot tell them apart
    q = eight.joints
    assert np.linalg.norm(q[1] - q[5]) > np.deg2rad(20)
    assert (np.ptp(q, axis=0) > np.deg2rad(15)).sum() >= 3


def test_planes_and_one_genuinely_3d():
    def flatness(points):
        centred = points[:-1] - points[:-1].mean(axis=0)
        return np.linalg.svd(centred, compute_uv=False)[-1]

    by_name = {e.name: e for e in EIGHTS}
    assert np.ptp(by_name["vertical_gerono"].points[:, 0]) < 1e-12  # the y-z plane
    assert np.ptp(by_name["horizontal_bernoulli"].points[:, 2]) < 1e-12  # x-y
    assert np.ptp(by_name["sagittal_gerono"].points[:, 1]) < 1e-12  # x-z
    assert flatness(by_name["saddle_3d"].points) > 0.02  # no plane contains it


def test_arrays_are_read_only(eight):
    with pytest.raises(ValueError):
        eight.joints[0, 0] = 1.0
    with pytest.raises(ValueError):
        eight.points[0, 0] = 1.0


def test_dense_jtraj_passes_every_state(eight):
    q = eight.dense(dt=1e-2, segment_time=0.5)
    assert q.shape == (8 * 50 + 1, 6)
    assert np.allclose(q[::50], eight.joints, atol=1e-12)
    assert np.abs(np.diff(q, axis=0)).max() < np.deg2rad(5)


def test_dense_mstraj_is_closed_and_smooth(eight):
    q = eight.dense(dt=1e-2, segment_time=0.5, method="mstraj", tacc=0.1)
    assert np.allclose(q[0], eight.joints[0]) and np.allclose(q[-1], eight.joints[0])
    assert np.abs(np.diff(q, axis=0)).max() < np.deg2rad(5)


def test_desired_goes_round():
    e = EIGHTS[0]
    d = e.desired(10)
    assert np.array_equal(d[:8], e.joints[1:9])
    assert np.array_equal(d[8:], e.joints[1:3])


def test_visited_and_reproduced_on_synthetic_paths():
    e = EIGHTS[0]
    whole = e.joints
    assert e.visited(whole) == (0, 1, 2, 3, 5, 6, 7)
    assert e.reproduced(whole) == (0, 1, 2, 3, 5, 6, 7)
    lobe = e.joints[[0, 1, 2, 3, 4, 1, 2, 3, 4]]
    assert e.visited(lobe) == (0, 1, 2, 3)
    assert e.lobes_visited(lobe) == (0,)
    # states 2, 3, 6, 7 reached from a point between the lobes: visited, not in order
    blend = (e.joints[1] + e.joints[5]) / 2
    wander = np.vstack(
        [
            e.joints[0],
            blend,
            e.joints[2],
            e.joints[3],
            e.joints[4],
            blend,
            e.joints[6],
            e.joints[7],
            e.joints[0],
        ]
    )
    assert e.visited(wander) == (0, 2, 3, 6, 7)
    assert e.reproduced(wander) == (0, 3, 7)


def test_bad_inputs():
    e = EIGHTS[0]
    with pytest.raises(ValueError, match="eight must be one of"):
        get_eight("circle")
    with pytest.raises(ValueError, match="path must have 6 columns"):
        e.visited(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="method must be one of"):
        e.dense(method="spline")


# ---- the shipped joints (issue 20): the IK's result computed once, the same on every machine


def test_the_shipped_joints_are_what_the_ik_gives_within_1e_12(eight):
    from vqtam.robot.paths.eights import solve_eight

    again = solve_eight(eight.name)
    assert np.abs(again.joints - eight.joints).max() < 1e-12
    assert np.abs(again.rotation - eight.rotation).max() == 0.0


def test_the_toolboxs_own_ik_agrees_with_the_shipped_joints_within_1e_12(eight):
    from spatialmath import SE3

    from vqtam.robot.paths.eights import IK_CONFIG, unwrap_into_limits

    robot = puma560()
    sol = robot.ikine_a([SE3.Rt(eight.rotation, p) for p in eight.points[:8]], config=IK_CONFIG)
    q, prev = np.array(sol.q), np.array(robot.qn)
    qlim = np.array(robot.qlim)
    for k in range(8):
        q[k] = prev = unwrap_into_limits(q[k], prev, qlim)
    assert np.abs(q - eight.joints[:8]).max() < 1e-12


@pytest.mark.blas
def test_the_eights_bits_are_the_shipped_ones():
    import hashlib

    from vqtam.robot.paths.eights_joints import EIGHT_JOINTS

    for e in EIGHTS:
        assert np.array_equal(e.joints, np.array(EIGHT_JOINTS[e.name]))
    both = np.concatenate(
        [np.r_[e.joints.ravel(), e.points.ravel(), e.rotation.ravel()] for e in EIGHTS]
    )
    assert hashlib.sha256(both.tobytes()).hexdigest()[:16] == EIGHTS_DIGEST


EIGHTS_DIGEST = "9a231f4cc406ebc7"  # the same under every OpenBLAS kernel
