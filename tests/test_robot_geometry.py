"""The arm's collision model on its real geometry (issue 16, items 1 and 2).

The capsules contain the meshes; the supervisor's distance is never larger than the brute-force
distance to the mesh triangles (generated cases on three arms); the MuJoCo scene measures the
same distances; the swept check's spacing keeps every point of the arm within half the spacing
of a checked configuration; a 10 mm ball on the gripper's path between two states stops the
kinematic, dynamic and MuJoCo runs before contact, which the skeleton model lets through.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vqtam.robot import DynamicPuma, KinematicPuma, Supervisor, get_eight, reproduce
from vqtam.robot.plants.arm_geometry import _fkine_frames, arm_geometry, fit_capsule
from vqtam.robot.plants.arms import joint_limits, resolve_arm
from vqtam.robot.plants.obstacles import Box, Floor, Sphere
from vqtam.robot.safety.arm_collision import ArmCollision, segment_clear

EIGHT = get_eight("vertical_gerono")
ARMS = ("Puma560", "Panda", "UR5")


# ---------------------------------------------------------------------- brute force
def point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance of point p (3,) to each triangle (m, 3, 3): Ericson 2005, 5.1.5, vectorised."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    den = np.where(np.abs(va + vb + vc) > 1e-30, va + vb + vc, 1e-30)
    v, w = vb / den, vc / den
    q = a + v[:, None] * ab + w[:, None] * ac  # inside the face
    with np.errstate(divide="ignore", invalid="ignore"):
        cases = [
            ((d1 <= 0) & (d2 <= 0), a),
            ((d3 >= 0) & (d4 <= d3), b),
            ((d6 >= 0) & (d5 <= d6), c),
            ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + (d1 / (d1 - d3))[:, None] * ab),
            ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + (d2 / (d2 - d6))[:, None] * ac),
            (
                (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0),
                b + ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None] * (c - b),
            ),
        ]
    for mask, point in reversed(cases):  # the first case that applies wins
        q = np.where(mask[:, None], point, q)
    return np.linalg.norm(q - p, axis=1)


def mesh_distance(robot, geometry, q, centre) -> float:
    """The distance of a point to the arm's meshes at q, over every triangle of every link."""
    frames = _fkine_frames(robot, q)
    best = np.inf
    for link, tri in geometry.meshes.items():
        T = frames[link]
        world = tri @ T[:3, :3].T + T[:3, 3]
        best = min(best, float(point_triangle_distance(np.asarray(centre), world).min()))
    return best


def capsule_surface_distance(w0, w1, r, centre) -> float:
    """Distance of a point to a capsule by sampling its segment finely (a brute-force peer)."""
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    return float(np.linalg.norm(w0 + s * (w1 - w0) - centre, axis=1).min() - r)


def test_the_brute_force_distance_is_right_on_a_unit_triangle():
    tri = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    for p, d in [
        ((0.2, 0.2, 0.5), 0.5),
        ((-1, 0, 0), 1.0),
        ((0.5, 0.5, 0), 0.0),
        ((1, 1, 0), 0.5**0.5),
    ]:
        assert point_triangle_distance(np.array(p, float), tri)[0] == pytest.approx(d)


# ---------------------------------------------------------------------- the cover
@pytest.mark.parametrize("name", ["Puma560", "Panda"])
def test_the_capsules_contain_every_mesh_vertex(name):
    g = arm_geometry(name)
    assert g.source == "meshes"
    for link, tri in g.meshes.items():
        v = tri.reshape(-1, 3)
        caps = np.flatnonzero(g.link == link)
        inside = np.zeros(len(v), dtype=bool)
        for c in caps:
            u = g.p1[c] - g.p0[c]
            t = np.clip((v - g.p0[c]) @ u / max(u @ u, 1e-30), 0, 1)
            inside |= np.linalg.norm(v - g.p0[c] - t[:, None] * u, axis=1) <= g.radius[c]
        assert inside.all(), f"{name} link {link}: {(~inside).sum()} vertices outside"


def test_the_puma_geometry_has_the_pedestal_the_gripper_and_self_collision_pairs():
    g = arm_geometry("Puma560")
    assert "pedestal" in g.labels and "link 6 (gripper)" in g.labels
    # the gripper reaches about 243 mm beyond the wrist centre (the old tool point)
    far = max(np.linalg.norm(g.p0[c]) + g.radius[c] for c in np.flatnonzero(g.link == 6))
    assert far > 0.2
    links = {(int(g.link[i]), int(g.link[j])) for i, j in g.pairs}
    assert all(abs(a - b) >= 2 for a, b in links)
    assert (0, 6) in links and (2, 6) in links  # the gripper against the pedestal, upper arm


@given(st.lists(st.floats(-3, 3), min_size=30, max_size=30))
@settings(max_examples=30, deadline=None)
def test_a_fitted_capsule_contains_its_points(raw):
    pts = np.array(raw).reshape(10, 3) * np.array([1.0, 0.2, 0.05])
    a, b, r = fit_capsule(pts)
    u = b - a
    t = np.clip((pts - a) @ u / max(u @ u, 1e-30), 0, 1)
    assert np.all(np.linalg.norm(pts - a - t[:, None] * u, axis=1) <= r + 1e-12)


# ---------------------------------------------------------------------- never optimistic
def _random_config(robot, u):
    lo, hi = joint_limits(robot)
    return lo + (hi - lo) * np.asarray(u)


@pytest.mark.parametrize("name", ARMS)
@given(data=st.data())
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_supervisor_distance_is_never_larger_than_the_mesh_distance(name, data):
    robot = resolve_arm(name)
    g = arm_geometry(robot)
    u = data.draw(st.lists(st.floats(0.0, 1.0), min_size=robot.n, max_size=robot.n))
    q = _random_config(robot, u)
    frames = _fkine_frames(robot, q)
    w0, w1 = g.world(frames)
    # a ball near a random capsule of the arm: within 0.3 m of its segment
    c = data.draw(st.integers(0, g.n_capsules - 1))
    s = data.draw(st.floats(0.0, 1.0))
    off = np.array(data.draw(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)))
    centre = w0[c] + s * (w1[c] - w0[c]) + off
    radius = data.draw(st.floats(0.005, 0.1))
    model = ArmCollision(robot, [Sphere(tuple(centre), radius)], 0.0, self_collision=False)
    mine = model.distances(q)[0]
    if g.source == "meshes":  # against every triangle of the meshes
        truth = mesh_distance(robot, g, q, centre) - radius
        assert mine.min() <= truth + 1e-9
    for k in range(g.n_capsules):  # each capsule's distance equals a brute-force one
        peer = capsule_surface_distance(w0[k], w1[k], g.radius[k], centre) - radius
        assert mine[k] == pytest.approx(peer, abs=1e-3 * max(1.0, np.linalg.norm(w1[k] - w0[k])))
        assert mine[k] <= peer + 1e-9


@given(data=st.data())
@settings(max_examples=25, deadline=None)
def test_the_box_distance_is_a_lower_bound_within_10_um(data):
    robot = resolve_arm("Puma560")
    q = _random_config(robot, data.draw(st.lists(st.floats(0, 1), min_size=6, max_size=6)))
    lo = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    size = np.array(data.draw(st.lists(st.floats(0.01, 0.5), min_size=3, max_size=3)))
    box = Box(tuple(lo), tuple(lo + size))
    model = ArmCollision(robot, [box], 0.0, self_collision=False)
    w0, w1 = model.geometry.world(model.frames(q))
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    for k in range(model.geometry.n_capsules):
        pts = w0[k] + s * (w1[k] - w0[k])
        peer = box.signed_distance(pts).min() - model.geometry.radius[k]
        got = model.distances(q)[0, k]
        assert got <= peer + 1e-12 and got >= peer - 1e-5 - 1e-3 * np.linalg.norm(w1[k] - w0[k])


# ---------------------------------------------------------------------- MuJoCo: the same shapes
def test_the_mujoco_scene_measures_the_supervisors_distances_within_1_mm():
    mujoco = pytest.importorskip("mujoco")
    from vqtam.robot.plants.kinematics import puma560
    from vqtam.robot.plants.mujoco.model import puma560_model

    rng = np.random.default_rng(16)
    obstacles = [
        Sphere((0.5, 0.2, 0.6), 0.05),
        Box((0.3, -0.5, 0.1), (0.6, -0.2, 0.4)),
        Floor(0.3),
    ]
    m = puma560_model(obstacles=obstacles, clearance=0.05)
    d = mujoco.MjData(m)
    model = ArmCollision(puma560(), obstacles, 0.05)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, k) for k in range(m.ngeom)]
    checked = 0
    for _ in range(40):
        q = _random_config(puma560(), rng.uniform(size=6))
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mine = model.distances(q)
        for o in range(len(obstacles)):
            for c in np.flatnonzero(model.geometry.link > 0):
                theirs = mujoco.mj_geomDistance(
                    m, d, names.index(f"collision{c}"), names.index(f"obstacle{o}"), 10.0, None
                )
                if min(theirs, mine[o, c]) >= 0:  # apart: the same distance
                    assert abs(theirs - mine[o, c]) < 1e-3
                    checked += 1
                else:  # penetrating (depths are defined differently): the same verdict
                    assert theirs < 1e-3 and mine[o, c] < 1e-3
    assert checked > 500


# ---------------------------------------------------------------------- the sweep's spacing
@pytest.mark.parametrize("name", ARMS)
def test_no_point_of_the_arm_moves_more_than_half_the_spacing_from_a_checked_configuration(name):
    robot = resolve_arm(name)
    rng = np.random.default_rng(3)
    spacing = 0.05
    model = ArmCollision(robot, [], spacing, self_collision=False)
    g = model.geometry
    # the points of the arm: mesh vertices, or the capsules' ends pushed out by their radius
    pts = {link: tri.reshape(-1, 3)[::7] for link, tri in (g.meshes or {}).items()} or {
        int(g.frame[c]): np.vstack([g.p0[c], g.p1[c]]) + g.radius[c] for c in range(g.n_capsules)
    }

    def points(q):
        F = _fkine_frames(robot, q)
        return np.vstack([v @ F[k][:3, :3].T + F[k][:3, 3] for k, v in pts.items()])

    for _ in range(4):
        qa = _random_config(robot, rng.uniform(size=robot.n))
        qb = qa + rng.uniform(-0.6, 0.6, robot.n)
        n = model.n_sweep(qa, qb, spacing)
        checked = [points(qa + i / n * (qb - qa)) for i in range(n + 1)]
        for s in np.linspace(0.0, 1.0, 4 * n + 1):
            nearest = checked[round(s * n)]
            moved = np.linalg.norm(points(qa + s * (qb - qa)) - nearest, axis=1).max()
            assert moved <= spacing / 2 + 1e-9
        # the bound is not loose by orders of magnitude: the count is within 30x of the motion
        assert n <= 30 * max(
            1,
            np.ceil(
                2
                * max(np.linalg.norm(checked[i + 1] - checked[i], axis=1).max() for i in range(n))
                * n
                / spacing
            ),
        )


# ---------------------------------------------------------------------- attack: a thin ball
def gripper_ball(k=4):
    """A 10 mm ball where the gripper's tip passes half way from state k to k + 1 of the eight
    (k = 4: no other motion of the eight comes near it, every state is 76 mm clear)."""
    from vqtam.robot.plants.kinematics import puma560

    robot, g = puma560(), arm_geometry("Puma560")
    v = g.meshes[6].reshape(-1, 3)
    tip = v[np.argmax(v[:, 2])]
    a, b = EIGHT.cycle[k], EIGHT.cycle[k + 1]
    T = _fkine_frames(robot, (a + b) / 2)[6]
    return Sphere(tuple(T[:3, :3] @ tip + T[:3, 3]), 0.01), a, b


def closest(trace, ball) -> float:
    """Smallest distance of the arm's meshes to the ball over a recorded trace (every 5th)."""
    from vqtam.robot.plants.kinematics import puma560

    robot, g = puma560(), arm_geometry("Puma560")
    qs = np.vstack(trace)[::5]
    return min(mesh_distance(robot, g, q, np.array(ball.center)) for q in qs) - ball.radius


class Sequential:
    """A model that plays the eight's states in order (the crossing, states 0 and 4, is one
    joint configuration, so a nearest-state replay would never leave the first lobe)."""

    memory, n_dims_ = 1, 6

    def __init__(self, states):
        self.states, self.k = np.asarray(states), 0

    def predict_next(self, history):
        self.k += 1
        return self.states[self.k % len(self.states)]


def run(plant, sup, n_steps=6):
    return reproduce(Sequential(EIGHT.cycle), plant, EIGHT.cycle[:1], n_steps, sup)


def test_the_ball_is_clear_of_the_arm_at_the_states_and_on_the_gripper_path_between():
    from vqtam.robot.plants.kinematics import puma560

    ball, a, b = gripper_ball()
    g = arm_geometry("Puma560")
    for q in (a, b):
        assert mesh_distance(puma560(), g, q, np.array(ball.center)) > 0.06
    mid = mesh_distance(puma560(), g, (a + b) / 2, np.array(ball.center))
    assert mid < 1e-3  # the tip passes through the ball's centre


@pytest.mark.parametrize("plant_kind", ["kinematic", "dynamic"])
def test_a_ball_on_the_gripper_path_between_two_states_stops_the_run_before_contact(plant_kind):
    ball, a, b = gripper_ball()

    def plant():
        if plant_kind == "kinematic":  # at the start: the move there is swept-checked too
            return KinematicPuma(0.0, q0=EIGHT.cycle[0])
        return DynamicPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3)

    old = plant()
    skeleton = Supervisor(obstacles=[ball], link_radius=0.02, geometry="skeleton")
    passed = run(old, skeleton)
    assert passed.completed  # today's skeleton check lets the gripper through the ball
    new = plant()
    log = run(new, Supervisor(obstacles=[ball], link_radius=0.02))
    assert log.stop_reason == "collision" and "link 6 (gripper)" in log.stop_message
    assert log.n_steps == 4  # states 1-4 reached; the motion to state 5 is never sent
    if plant_kind == "dynamic":
        assert closest(old.trace, ball) < 0  # the old run went through it
        assert closest(new.trace, ball) > 0  # stopped before contact


def test_a_ball_on_the_gripper_path_stops_the_mujoco_run_before_contact():
    pytest.importorskip("mujoco")
    from vqtam.robot.plants.mujoco import MujocoPuma

    ball, a, b = gripper_ball()
    plant = MujocoPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3, obstacles=[ball],
                       clearance=0.02)  # fmt: skip
    log = run(plant, Supervisor(obstacles=[ball], link_radius=0.02))
    assert log.stop_reason == "collision" and "gripper" in log.stop_message
    assert closest(plant.trace, ball) > 0
    # the plant's own per-step check on the same capsules stops it when the supervisor is off
    alone = MujocoPuma(q0=EIGHT.cycle[0], record=True, settle_time=0.3, obstacles=[ball],
                       clearance=0.02)  # fmt: skip
    log = run(alone, Supervisor.feedback_only())
    assert log.stop_reason == "collision" and "collision" in log.stop_message
    assert closest(alone.trace, ball) > 0


# ---------------------------------------------------------------------- the clean entry point
def test_segment_clear_answers_for_a_configuration_and_a_motion():
    from vqtam.robot.plants.kinematics import puma560

    ball, a, b = gripper_ball()
    assert segment_clear(puma560(), None, a, [ball], 0.02) is None
    assert segment_clear(puma560(), None, b, [ball], 0.02) is None
    hit = segment_clear(puma560(), a, b, [ball], 0.02)
    assert hit is not None and 0 < hit.s < 1 and hit.label == "link 6 (gripper)"
    assert segment_clear(puma560(), a, b, [str(ball)], 0.02).s == hit.s  # spec strings too


def test_the_gripper_folded_down_onto_the_pedestal_is_a_self_collision():
    from vqtam.robot.plants.kinematics import puma560

    model = ArmCollision(puma560(), [], 0.05)
    assert model.sweep(None, EIGHT.cycle[0], None) is None
    folded = np.deg2rad([44.0, 28.0, -214.0, -105.0, 63.0, 220.0])  # inside the joint limits
    hit = model.sweep(None, folded, None)
    assert hit is not None and str(hit.obstacle) == "link 6 (gripper) (self-collision)"
    assert hit.label == "pedestal"
    assert (
        ArmCollision(puma560(), [], 0.05, self_collision=False).sweep(None, folded, None) is None
    )
