"""A ``--robot-file`` arm's collision model is the file's own ``<collision>`` geometry (issue 16,
item 1): covering capsules (never optimistic against the meshes), the same capsules in the
supervisor and the MuJoCo scene, skeleton capsules only where a link has none (said in a warning
naming it), and self-collision between non-adjacent links in both."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

mujoco = pytest.importorskip("mujoco")

import rtbdata  # noqa: E402

from robot_faults import Playback  # noqa: E402
from test_robot_geometry import mesh_distance  # noqa: E402
from vqtam.robot import Supervisor, reproduce  # noqa: E402
from vqtam.robot.plants.arm_geometry import _fkine_frames, arm_geometry  # noqa: E402
from vqtam.robot.plants.arms import joint_limits  # noqa: E402
from vqtam.robot.plants.file_geometry import read_mesh  # noqa: E402
from vqtam.robot.plants.mujoco import plant_from_file  # noqa: E402
from vqtam.robot.plants.mujoco.packages import toolbox_robot  # noqa: E402
from vqtam.robot.plants.obstacles import Sphere  # noqa: E402
from vqtam.robot.safety.arm_collision import ArmCollision  # noqa: E402
from vqtam.robot.safety.capsule_kernels import segment_distance  # noqa: E402

XACRO = Path(rtbdata.__file__).parent / "xacro"
IIWA = XACRO / "kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf"
URDFS = {
    "irb140": XACRO / "abb_irb140_description/urdf/irb140.urdf",
    "iiwa": IIWA,
    "kr16": XACRO / "kuka_description/kuka_kr16/urdf/kr16_2.urdf",
}


def _arm(name):
    robot = toolbox_robot(URDFS[name])
    return robot, arm_geometry(robot)


@pytest.mark.parametrize("name", sorted(URDFS))
def test_every_link_of_rtb_datas_urdfs_gets_capsules_from_its_collision_mesh(name):
    robot, g = _arm(name)
    assert g.source == "file" and not g.skeleton_links
    moving = {lk.name for lk in robot.links if lk.isjoint}
    assert moving <= set(g.link_names)  # every moving link, from its own mesh
    assert set(g.meshes) == set(int(f) for f in g.frame)  # what they cover: the meshes
    assert len(g.pairs) > 0 and np.all(np.abs(np.diff(g.link[g.pairs], axis=1)) >= 2)


@pytest.mark.parametrize("name", sorted(URDFS))
def test_the_capsules_contain_every_collision_mesh_vertex(name):
    _, g = _arm(name)
    for k, tri in g.meshes.items():
        caps = np.flatnonzero(g.frame == k)
        for v in tri.reshape(-1, 3)[::7]:
            inside = [segment_distance(v, v, g.p0[c], g.p1[c]) - g.radius[c] for c in caps]
            assert min(inside) <= 1e-9


@pytest.mark.parametrize("name", sorted(URDFS))
@given(data=st.data())
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_supervisor_is_never_optimistic_against_the_file_meshes(name, data):
    robot, g = _arm(name)
    lo, hi = joint_limits(robot)
    u = np.array(data.draw(st.lists(st.floats(0, 1), min_size=robot.n, max_size=robot.n)))
    q = lo + (hi - lo) * u
    frames = _fkine_frames(robot, q)
    k = data.draw(st.sampled_from(sorted(g.meshes)))
    v = g.meshes[k].reshape(-1, 3)
    T = frames[k]
    near = v[data.draw(st.integers(0, len(v) - 1))] @ T[:3, :3].T + T[:3, 3]
    offset = np.array(data.draw(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)))
    point = near + offset
    model = ArmCollision(robot, [Sphere(tuple(point), 1e-6)], 0.01)
    supervisor = float(model.distances(q).min()) + 1e-6
    assert supervisor <= mesh_distance(robot, g, q, point) + 1e-9


def test_the_brute_force_peer_sees_a_box_urdf_exactly(tmp_path):
    urdf = tmp_path / "boxes.urdf"
    urdf.write_text(
        """<robot name="boxes">
        <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
        </link>
        <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
          ixy="0" ixz="0" iyz="0"/></inertial>
          <collision><origin xyz="0 0 0.25" rpy="0 0 0"/>
          <geometry><cylinder radius="0.04" length="0.5"/></geometry></collision></link>
        <link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
          ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
          <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"
          effort="10" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
          <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"
          effort="10" velocity="1"/></joint>
        </robot>"""
    )
    robot = toolbox_robot(urdf)
    with pytest.warns(UserWarning, match=r"boxes.urdf: link\(s\) 'l2' have no <collision>"):
        g = arm_geometry(robot)
    assert g.skeleton_links == ("l2",) and g.source == "file+skeleton"
    cyl = [c for c in range(g.n_capsules) if g.link_names[c] == "l1"]
    assert len(cyl) == 1 and g.radius[cyl[0]] == pytest.approx(0.04)
    ends = sorted([g.p0[cyl[0]][2], g.p1[cyl[0]][2]])
    assert ends == pytest.approx([0.0, 0.5])  # the cylinder's axis, in l1's frame
    box = np.flatnonzero(np.array(g.link_names) == "base")
    corners = g.meshes[int(g.frame[box[0]])].reshape(-1, 3)
    assert np.all(np.abs(corners) <= [0.1 + 1e-12, 0.1 + 1e-12, 0.05 + 1e-12])
    for v in corners:
        assert min(segment_distance(v, v, g.p0[c], g.p1[c]) - g.radius[c] for c in box) <= 1e-9


def test_obj_and_stl_meshes_read_the_same_triangles(tmp_path):
    stl = XACRO / "kuka_description/kuka_kr16/meshes/kr16_2/collision/link_1.stl"
    tri = read_mesh(stl)
    verts, idx = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in verts]
    lines += ["f " + " ".join(f"{i + 1}/1/1" for i in face) for face in idx.reshape(-1, 3)]
    (tmp_path / "m.obj").write_text("\n".join(lines))
    assert np.array_equal(read_mesh(tmp_path / "m.obj"), tri)
    with pytest.raises(ValueError, match="reads STL, OBJ and DAE, not .ply"):
        read_mesh(tmp_path / "m.ply")


def test_a_dae_mesh_is_read_in_metres_with_its_node_matrix(tmp_path):
    dae = tmp_path / "t.dae"
    dae.write_text(
        """<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <asset><unit meter="0.001"/></asset>
 <library_geometries><geometry id="g"><mesh>
  <source id="p"><float_array id="pa" count="12">0 0 0 1000 0 0 0 1000 0 1000 1000 0</float_array>
  </source>
  <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
  <polylist count="1"><input semantic="VERTEX" source="#v" offset="0"/><vcount>4</vcount>
   <p>0 1 3 2</p></polylist>
 </mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node>
  <matrix>1 0 0 0 0 1 0 0 0 0 1 500 0 0 0 1</matrix><instance_geometry url="#g"/>
 </node></visual_scene></library_visual_scenes>
</COLLADA>"""
    )
    tri = read_mesh(dae)
    assert tri.shape == (2, 3, 3)  # the quad, fanned
    assert np.allclose(tri[..., 2], 0.5) and np.isclose(tri[..., :2].max(), 1.0)


# ---------------------------------------------------------------------- the MuJoCo scene
def test_the_mujoco_scene_of_a_file_arm_measures_the_supervisors_distances():
    ball = Sphere((0.4, 0.2, 0.9), 0.05)
    plant = plant_from_file(IIWA, torque_limits=None, obstacles=[ball], clearance=0.05)
    m, d = plant.model, mujoco.MjData(plant.model)
    model = ArmCollision(plant.robot, [ball], 0.05)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, k) for k in range(m.ngeom)]
    ob = names.index("obstacle0")
    rng = np.random.default_rng(16)
    lo, hi = joint_limits(plant.robot)
    checked = 0
    for _ in range(30):
        q = lo + (hi - lo) * rng.uniform(size=7)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mine = model.distances(q)[0]
        for c in range(model.geometry.n_capsules):
            theirs = mujoco.mj_geomDistance(m, d, names.index(f"collision{c}"), ob, 10.0, None)
            if min(theirs, mine[c]) >= 0:
                assert abs(theirs - mine[c]) < 1e-3
                checked += 1
    assert checked > 150
    # the file's meshes are drawn, not collided: only the capsules touch the obstacle
    meshes = [k for k in range(m.ngeom) if m.geom_type[k] == mujoco.mjtGeom.mjGEOM_MESH]
    assert meshes and all(m.geom_contype[k] == m.geom_conaffinity[k] == 0 for k in meshes)


def _tip_ball(robot, g, a, b, radius=0.01):
    """A ball where the point of link 7's mesh farthest from its origin passes half way
    a -> b."""
    k = max(g.meshes)
    v = g.meshes[k].reshape(-1, 3)
    tip = v[np.argmax(np.linalg.norm(v, axis=1))]
    T = _fkine_frames(robot, (a + b) / 2)[k]
    return Sphere(tuple(T[:3, :3] @ tip + T[:3, 3]), radius)


def _closest(robot, g, trace, ball):
    qs = np.vstack(trace)[::5]
    return min(mesh_distance(robot, g, q, np.array(ball.center)) for q in qs) - ball.radius


def test_a_ball_on_a_file_arms_link_path_stops_the_run_before_contact():
    robot, g = _arm("iiwa")
    a = np.deg2rad([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    b = np.deg2rad([40.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    ball = _tip_ball(robot, g, a, b)
    for q in (a, b):  # clear at both states: only the motion between passes through it
        assert mesh_distance(robot, g, q, np.array(ball.center)) - ball.radius > 0.03
    plant = plant_from_file(
        IIWA, torque_limits=None, obstacles=[ball], clearance=0.02, q0=a, record=True
    )
    plant.settle_time = 0.3
    sup = Supervisor(obstacles=[ball], link_radius=0.02)
    log = reproduce(Playback([a, b, b]), plant, a[None, :], 2, sup)
    assert log.stop_reason == "collision" and "link_7" in log.stop_message
    assert _closest(robot, g, plant.trace, ball) > 0  # stopped before contact
    moved = np.rad2deg(np.abs(np.vstack(plant.trace)[:, 0] - a[0]).max())
    assert moved < 1.0  # by the supervisor: the motion was never sent (joint 1 stayed)


#: A 1 cm ball on top of the iiwa's link-6 housing half way a -> b (a vertex of its collision
#: mesh, 8.5 cm from the frame-origin skeleton all along the motion, 37 cm clear at a and b).
HOUSING_BALL = Sphere((0.74143, 0.02595, 0.44931), 0.01)


def test_a_ball_the_old_skeleton_misses_stops_the_file_arm_before_it_is_sent():
    robot, g = _arm("iiwa")
    a = np.deg2rad([-40.0, 60.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    b = np.deg2rad([40.0, 60.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    ball = HOUSING_BALL
    for q in (a, b):
        assert mesh_distance(robot, g, q, np.array(ball.center)) - ball.radius > 0.3
    kw = {"obstacles": [ball], "clearance": 0.02, "q0": a, "record": True}
    kw |= {"max_following_error_deg": None, "settle_time": 0.3}
    # the old model (the skeleton, what a file arm used to get) sends the motion
    old = plant_from_file(IIWA, torque_limits=None, **kw)
    sup = Supervisor(obstacles=[ball], link_radius=0.02, geometry="skeleton")
    reproduce(Playback([a, b, b]), old, a[None, :], 2, sup)
    assert np.rad2deg(np.vstack(old.trace)[:, 0].max() - a[0]) > 20  # it moved on
    new = plant_from_file(IIWA, torque_limits=None, **kw)
    log = reproduce(Playback([a, b, b]), new, a[None, :], 2, Supervisor(obstacles=[ball],
                    link_radius=0.02))  # fmt: skip
    assert log.stop_reason == "collision" and "link_6" in log.stop_message
    assert np.rad2deg(np.vstack(new.trace)[:, 0].max() - a[0]) < 1.0  # never sent
    assert _closest(robot, g, new.trace, ball) > 0


# ---------------------------------------------------------------------- self-collision
FOLDED_IIWA = np.deg2rad([49.0, -97.0, -16.0, 115.0, -66.0, -76.0, 135.0])  # link 7 on link 2


def _mujoco_self_contact(model, q):
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_forward(model, d)
    pairs = {frozenset(p) for p in zip(model.pair_geom1, model.pair_geom2, strict=True)}
    return [c.dist for c in d.contact[: d.ncon] if frozenset((c.geom1, c.geom2)) in pairs]


@pytest.mark.parametrize("arm", ["puma", "iiwa"])
def test_the_supervisor_and_mujoco_agree_on_an_arm_folded_onto_itself(arm):
    if arm == "puma":
        from vqtam.robot import get_eight
        from vqtam.robot.plants.kinematics import puma560
        from vqtam.robot.plants.mujoco.model import puma560_model

        robot, model = puma560(), puma560_model()
        folded = np.deg2rad([44.0, 28.0, -214.0, -105.0, 63.0, 220.0])
        free = get_eight("vertical_gerono").cycle[0]
    else:
        plant = plant_from_file(IIWA, torque_limits=None)
        robot, model, folded = plant.robot, plant.model, FOLDED_IIWA
        free = np.deg2rad([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    sup = ArmCollision(robot, [], 0.05)
    assert model.npair == len(sup.pairs) > 0  # the supervisor's pairs, as MuJoCo pairs
    assert sup.sweep(None, free, None) is None and _mujoco_self_contact(model, free) == []
    hit = sup.sweep(None, folded, None)
    assert hit is not None and "self-collision" in str(hit.obstacle)
    assert min(_mujoco_self_contact(model, folded)) < 0  # MuJoCo: penetrating too
    # and the same verdict at random configurations (the supervisor judges a configuration
    # at contact; MuJoCo reports the pair within SELF_MARGIN, 1 mm, so "< 0" is contact)
    lo, hi = joint_limits(robot)
    rng = np.random.default_rng(3)
    verdicts = []
    for _ in range(150):
        q = lo + (hi - lo) * rng.uniform(size=len(lo))
        theirs = _mujoco_self_contact(model, q)
        verdicts.append((sup.sweep(None, q, None) is not None, bool(theirs) and min(theirs) < 0))
    assert all(a == b for a, b in verdicts)


def test_the_mujoco_plant_stops_a_self_collision_on_its_own():
    from vqtam.robot.plants.mujoco import ProtectiveStop

    start = np.deg2rad([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    plant = plant_from_file(
        IIWA, torque_limits=None, q0=start, settle_time=3.0, max_following_error_deg=None
    )
    with pytest.raises(ProtectiveStop, match="self-collision") as e:
        plant.command(FOLDED_IIWA)
    assert e.value.stop_reason == "collision"
    q = plant.read().q
    assert min(_mujoco_self_contact(plant.model, q) or [1.0]) > -0.01  # held near contact


# ---------------------------------------------------------------------- encoders (item 5)
def test_a_file_arm_gets_encoders_when_given_a_resolution():
    q0 = np.deg2rad([0.03, 30.03, 0.03, -60.03, 0.03, 60.03, 0.03])  # between 0.1-deg counts
    exact = plant_from_file(IIWA, torque_limits=None, q0=q0)
    assert np.array_equal(exact.read().q, q0)  # no resolution given: read exactly
    coarse = plant_from_file(
        IIWA, torque_limits=None, q0=q0, counts_per_rev=3600, encoder_noise_counts=0.0
    )
    counts = coarse.read().q * 3600 / (2 * np.pi)
    assert np.allclose(counts, np.round(counts)) and not np.array_equal(coarse.read().q, q0)
    noisy = [
        plant_from_file(
            IIWA,
            torque_limits=None,
            q0=q0,
            counts_per_rev=3600,
            random_state=s,
            encoder_noise_counts=3,
        )
        for s in (1, 2)
    ]
    assert not np.array_equal(noisy[0].read().q, noisy[1].read().q)  # the noise is drawn
    with pytest.raises(ValueError, match="encoder_noise_counts=0.5 needs counts_per_rev") as e:
        plant_from_file(IIWA, torque_limits=None, encoder_noise_counts=0.5)
    assert "\n" not in str(e.value)
