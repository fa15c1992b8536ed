"""An MJCF ``--robot-file`` arm gets a toolbox model from its body tree and the supervisor's
capsules from its own collision geoms (issue 16, item 1): MuJoCo's kinematics reproduced, every
collision geom inside the capsules, the supervisor never optimistic against the file's geoms,
the MuJoCo scene colliding through the same capsules, and a ball on a link's path stopping the
run before contact (an MJCF arm used to run with no supervisor geometry at all)."""

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

mujoco = pytest.importorskip("mujoco")

from robot_faults import Playback  # noqa: E402
from test_robot_geometry import point_triangle_distance  # noqa: E402
from vqtam.robot import Supervisor, reproduce  # noqa: E402
from vqtam.robot.plants.arm_geometry import _fkine_frames, arm_geometry  # noqa: E402
from vqtam.robot.plants.arms import joint_limits  # noqa: E402
from vqtam.robot.plants.kinematics import puma560  # noqa: E402
from vqtam.robot.plants.mujoco import plant_from_file  # noqa: E402
from vqtam.robot.plants.mujoco.file_geoms import collision_geoms  # noqa: E402
from vqtam.robot.plants.mujoco.file_robot import compiled_model, mjcf_robot  # noqa: E402
from vqtam.robot.plants.mujoco.model import write_mjcf  # noqa: E402
from vqtam.robot.plants.obstacles import Sphere  # noqa: E402
from vqtam.robot.safety.arm_collision import ArmCollision  # noqa: E402
from vqtam.robot.safety.capsule_kernels import segment_distance  # noqa: E402

CHAIN = Path(__file__).parent / "data" / "mjcf_chain.xml"


@pytest.fixture(scope="module")
def puma_xml(tmp_path_factory):
    """The MJCF of the MuJoCo PUMA 560 (what ``vqtam robot-xml`` writes)."""
    return write_mjcf(tmp_path_factory.mktemp("mjcf") / "puma.xml")


def _files(puma_xml):
    return {"chain": CHAIN, "puma": puma_xml}


def _at(model, q):
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_kinematics(model, d)
    return d


def _random_q(robot, rng):
    lo, hi = joint_limits(robot)
    return lo + (hi - lo) * rng.uniform(size=robot.n)


@pytest.mark.parametrize("arm", ["chain", "puma"])
def test_the_toolbox_model_places_every_body_where_mujoco_does(arm, puma_xml):
    path = _files(puma_xml)[arm]
    robot, (model, _) = mjcf_robot(path), compiled_model(path)
    assert robot.n == model.njnt  # joints off the body origin, tilted axes, a ref angle
    rng = np.random.default_rng(16)
    bodies = [lk for lk in robot.links if not lk.isjoint and lk.name != "world"]
    assert len(bodies) == model.njnt
    for _ in range(20):
        q = _random_q(robot, rng)
        d, F = _at(model, q), _fkine_frames(robot, q)
        for lk in bodies:
            b = model.body(lk.name).id
            assert np.allclose(F[lk.number][:3, 3], d.xpos[b], atol=1e-9)
            assert np.allclose(F[lk.number][:3, :3], d.xmat[b].reshape(3, 3), atol=1e-9)
        assert np.allclose(robot.fkine(q).t, d.xpos[model.body(bodies[-1].name).id], atol=1e-9)


def test_the_pumas_mjcf_gets_the_toolbox_pumas_capsules(puma_xml):
    robot, tb = mjcf_robot(puma_xml), puma560()
    g, ref = arm_geometry(robot), arm_geometry(tb)
    assert g.source == "file" and g.n_capsules == ref.n_capsules
    assert len(g.pairs) == len(ref.pairs) and np.allclose(g.reach(robot), ref.reach(tb), atol=1e-5)
    assert g.labels[0] == "world" and "link6" in g.labels  # named by the file's bodies
    rng = np.random.default_rng(5)
    for _ in range(10):  # the capsules the file stores (6 digits), on the toolbox's arm
        q = _random_q(tb, rng)
        (w0, w1), (t0, t1) = g.world(_fkine_frames(robot, q)), ref.world(_fkine_frames(tb, q))
        same = np.minimum(
            np.abs(w0 - t0).max(1) + np.abs(w1 - t1).max(1),
            np.abs(w0 - t1).max(1) + np.abs(w1 - t0).max(1),
        )
        assert same.max() < 1e-5 and np.abs(g.radius - ref.radius).max() < 1e-5


def test_the_chains_collision_geoms_and_only_they_are_covered():
    robot, (model, _) = mjcf_robot(CHAIN), compiled_model(CHAIN)
    g = arm_geometry(robot)
    names = [model.geom(k).name for k in collision_geoms(model)]
    assert "floor" not in names and "arm_look" not in names  # the ground, a visual geom
    assert set(names) == {"plinth", "post", "hub", "arm", "lump", "wedge", "rod", "hand"}
    assert g.source == "file" and set(g.labels) == {"world", "upper", "fore", "body6"}
    assert g.link[list(g.labels).index("world")] == 0  # the pedestal: fixed to the base
    assert len(g.pairs) and np.all(np.abs(np.diff(g.link[g.pairs], axis=1)) >= 2)


def _surface(model, k, rng, n=300):
    """Points (n, 3) on collision geom k's surface (a mesh: its vertices), in its frame."""
    G, t, s = mujoco.mjtGeom, int(model.geom_type[k]), model.geom_size[k]
    if t == G.mjGEOM_MESH:
        m = model.geom_dataid[k]
        a, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        return np.asarray(model.mesh_vert[a : a + nv], dtype=float)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if t == G.mjGEOM_SPHERE:
        return s[0] * u
    if t == G.mjGEOM_ELLIPSOID:
        return s[:3] * u
    if t == G.mjGEOM_BOX:
        c = rng.uniform(-1, 1, (n, 3))
        c[np.arange(n), rng.integers(0, 3, n)] = rng.choice([-1.0, 1.0], n)
        return c * s[:3]
    z = rng.uniform(-s[1], s[1], n)  # capsule: its cylinder and caps; cylinder: its side
    rim = np.column_stack([s[0] * u[:, :2] / np.linalg.norm(u[:, :2], axis=1, keepdims=True), z])
    if t == G.mjGEOM_CAPSULE:
        rim[: n // 3] = s[0] * u[: n // 3] + [0, 0, s[1]]
    else:
        rim[: n // 3, 2] = s[1]  # the flat end's rim
    return rim


@pytest.mark.parametrize("arm", ["chain", "puma"])
def test_every_point_of_every_collision_geom_is_inside_the_capsules(arm, puma_xml):
    path = _files(puma_xml)[arm]
    robot, (model, _) = mjcf_robot(path), compiled_model(path)
    g, rng = arm_geometry(robot), np.random.default_rng(1)
    for _ in range(3):
        q = _random_q(robot, rng)
        d = _at(model, q)
        w0, w1 = g.world(_fkine_frames(robot, q))
        for k in collision_geoms(model):
            pts = _surface(model, k, rng) @ d.geom_xmat[k].reshape(3, 3).T + d.geom_xpos[k]
            for p in pts[::3]:
                out = [segment_distance(p, p, w0[c], w1[c]) - g.radius[c] for c in range(len(w0))]
                assert min(out) <= 1e-9, model.geom(k).name


@pytest.mark.parametrize("arm", ["chain", "puma"])
def test_no_collision_geom_point_beyond_a_joint_is_farther_than_its_reach_from_its_axis(
    arm, puma_xml
):
    """R_j, the sweep's bound (a point beyond joint j moves at most R_j |dq_j|), checked on
    MuJoCo's own anchors and axes: the joints sit off their bodies' origins on tilted axes."""
    path = _files(puma_xml)[arm]
    robot, (model, _) = mjcf_robot(path), compiled_model(path)
    reach, rng = arm_geometry(robot).reach(robot), np.random.default_rng(7)

    def beyond(b, j):  # body b is joint j's body or below it
        while b and b != model.jnt_bodyid[j]:
            b = model.body_parentid[b]
        return b == model.jnt_bodyid[j]

    for _ in range(10):
        d = _at(model, _random_q(robot, rng))
        for k in collision_geoms(model):
            pts = _surface(model, k, rng) @ d.geom_xmat[k].reshape(3, 3).T + d.geom_xpos[k]
            for j in range(model.njnt):
                if beyond(int(model.geom_bodyid[k]), j):
                    rel = pts - d.xanchor[j]
                    off = rel - np.outer(rel @ d.xaxis[j], d.xaxis[j])
                    assert np.linalg.norm(off, axis=1).max() <= reach[j] + 1e-9


def _probe_model(path):
    """The file's model with a 1e-6 m probe ball on a mocap body (the brute-force peer)."""
    from vqtam.robot.plants.mujoco.model import load_model_file

    spec = load_model_file(path)
    body = spec.worldbody.add_body(name="probe", mocap=True)
    body.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[1e-6, 0, 0])
    return spec.compile()


def _file_distance(model, d, probe, geoms, point):
    """The distance of ``point`` to the file's own collision geoms: MuJoCo's for primitives,
    every triangle for a mesh (MuJoCo would measure its convex hull)."""
    d.mocap_pos[0] = point
    mujoco.mj_kinematics(model, d)
    best = np.inf
    for k in geoms:
        if model.geom_type[k] == mujoco.mjtGeom.mjGEOM_MESH:
            m = model.geom_dataid[k]
            v0, f0, nf = model.mesh_vertadr[m], model.mesh_faceadr[m], model.mesh_facenum[m]
            v = np.asarray(model.mesh_vert[v0 : v0 + model.mesh_vertnum[m]], dtype=float)
            tri = v[model.mesh_face[f0 : f0 + nf]]
            tri = tri @ d.geom_xmat[k].reshape(3, 3).T + d.geom_xpos[k]
            best = min(best, float(point_triangle_distance(point, tri).min()))
        else:
            best = min(best, mujoco.mj_geomDistance(model, d, probe, k, 10.0, None) + 1e-6)
    return best


@pytest.mark.parametrize("arm", ["chain", "puma"])
@given(data=st.data())
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_the_supervisor_is_never_optimistic_against_the_files_geoms(arm, puma_xml, data):
    path = _files(puma_xml)[arm]
    robot, model = mjcf_robot(path), _probe_model(path)
    geoms = [k for k in collision_geoms(model) if model.geom(k).name != "probe"]
    probe = model.geom("probe").id
    u = np.array(data.draw(st.lists(st.floats(0, 1), min_size=robot.n, max_size=robot.n)))
    lo, hi = joint_limits(robot)
    q = lo + (hi - lo) * u
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_kinematics(model, d)
    k = data.draw(st.sampled_from(geoms))
    offset = np.array(data.draw(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)))
    point = d.geom_xpos[k] + offset
    supervisor = float(ArmCollision(robot, [Sphere(tuple(point), 1e-6)], 0.01).distances(q).min())
    assert supervisor + 1e-6 <= _file_distance(model, d, probe, geoms, point) + 1e-9


def test_the_mujoco_scene_of_an_mjcf_arm_measures_the_supervisors_distances():
    ball = Sphere((0.25, 0.15, 0.55), 0.04)
    plant = plant_from_file(CHAIN, obstacles=[ball], clearance=0.05)
    m, d = plant.model, mujoco.MjData(plant.model)
    sup = ArmCollision(plant.robot, [ball], 0.05)
    assert m.npair == len(sup.pairs) > 0  # the supervisor's self pairs, as MuJoCo pairs
    ob = m.geom("obstacle0").id
    rng, checked = np.random.default_rng(16), 0
    for _ in range(40):
        q = _random_q(plant.robot, rng)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mine = sup.distances(q)[0]
        for c in range(sup.geometry.n_capsules):
            theirs = mujoco.mj_geomDistance(m, d, m.geom(f"collision{c}").id, ob, 10.0, None)
            if min(theirs, mine[c]) >= 0:
                assert abs(theirs - mine[c]) < 1e-3
                checked += 1
    assert checked > 150
    # the file's own geoms are drawn, not collided: only the capsules touch the obstacle
    own = [k for k in range(m.ngeom) if not m.geom(k).name.startswith(("collision", "obst"))]
    assert own and all(m.geom_contype[k] == m.geom_conaffinity[k] == 0 for k in own)


def test_a_body_without_collision_geoms_gets_a_skeleton_capsule_and_a_warning(tmp_path):
    xml = tmp_path / "bare.xml"
    xml.write_text(
        """<mujoco model="bare"><worldbody><body name="a">
        <joint name="j1" axis="0 0 1" range="-1 1"/><geom type="capsule" fromto="0 0 0 0.3 0 0"
        size="0.03"/><body name="b" pos="0.3 0 0"><joint name="j2" axis="0 1 0" range="-1 1"/>
        <geom type="box" size="0.1 0.02 0.02" pos="0.1 0 0" contype="0" conaffinity="0"/>
        </body></body></worldbody></mujoco>"""
    )
    with pytest.warns(UserWarning, match=r"bare.xml: link\(s\) 'b' have no collision geoms"):
        g = arm_geometry(mjcf_robot(xml))
    assert g.source == "file+skeleton" and g.skeleton_links == ("b",)


def test_an_mjcf_that_is_no_chain_of_hinges_is_named_and_runs_without_kinematics(tmp_path):
    xml = tmp_path / "slider.xml"
    xml.write_text(
        """<mujoco model="slider"><worldbody><body name="a">
        <joint name="turn" axis="0 0 1" range="-1 1"/><geom type="box" size="0.1 0.05 0.05"
        mass="2"/><body name="b"><joint name="slide" type="slide" axis="1 0 0" range="0 0.3"/>
        <geom type="box" size="0.05 0.05 0.05" mass="1"/></body></body></worldbody>
        <actuator><motor joint="turn"/><motor joint="slide"/></actuator></mujoco>"""
    )
    with pytest.raises(ValueError, match="joint 'slide' is a slide joint") as e:
        mjcf_robot(xml)
    assert "\n" not in str(e.value)
    assert plant_from_file(xml, torque_limits=None).robot is None


def test_a_ball_on_an_mjcf_links_path_stops_the_run_before_contact(puma_xml):
    robot = mjcf_robot(puma_xml)
    g = arm_geometry(robot)
    a = np.deg2rad([-20.0, 30.0, -120.0, 0.0, 45.0, 0.0])
    b = np.deg2rad([20.0, 30.0, -120.0, 0.0, 45.0, 0.0])
    tip = int(np.argmax(g.link))  # the gripper's far capsule, its end on the path
    w0, w1 = g.world(_fkine_frames(robot, (a + b) / 2))
    ball = Sphere(tuple(w0[tip] if w0[tip][2] < w1[tip][2] else w1[tip]), 0.01)
    model = ArmCollision(robot, [ball], 0.0)
    for q in (a, b):  # clear at both states: only the motion between passes through it
        assert model.distances(q).min() > 0.03
    plant = plant_from_file(puma_xml, obstacles=[ball], clearance=0.02, q0=a, record=True)
    plant.settle_time = 0.3
    log = reproduce(
        Playback([a, b, b]), plant, a[None, :], 2, Supervisor(obstacles=[ball], link_radius=0.02)
    )
    assert log.stop_reason == "collision" and "link6" in log.stop_message
    trace = np.vstack(plant.trace)
    assert min(model.distances(q).min() for q in trace[::5]) > 0  # stopped before contact
    assert np.rad2deg(np.abs(trace[:, 0] - a[0]).max()) < 1.0  # the motion was never sent
    # without the supervisor, the same motion goes through the ball (MuJoCo stops it there)
    free = plant_from_file(puma_xml, q0=a, record=True, settle_time=0.3)
    reproduce(Playback([a, b, b]), free, a[None, :], 2, Supervisor())
    through = np.vstack(free.trace)
    assert min(model.distances(q).min() for q in through[::5]) < 0


@pytest.fixture(scope="module")
def puma_model(tmp_path_factory):
    from vqtam.cli import main
    from vqtam.io import write_trajectory

    folder = tmp_path_factory.mktemp("pumafit")
    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    traj = np.deg2rad(
        np.stack([15 * np.sin(t), 30 + 0 * t, -120 + 10 * np.cos(t), 0 * t, 45 + 0 * t, 0 * t], 1)
    )
    write_trajectory(folder / "t.csv", traj)
    assert main(["fit", str(folder / "t.csv"), "--cyclic", "-o", str(folder / "m.npz")]) == 0
    return folder / "m.npz"


@pytest.mark.kernels
def test_the_cli_stops_an_mjcf_arm_on_an_obstacle_and_plots_it(puma_model, puma_xml, tmp_path,
                                                               capsys):  # fmt: skip
    from vqtam.cli import main
    from vqtam.robot import read_log

    log_path = tmp_path / "run.csv"
    argv = ["reproduce", str(puma_model), "-o", str(log_path), "--plant", "mujoco"]
    argv += ["--robot-file", str(puma_xml), "--steps", "4", "--settle-time", "1.0"]
    free = [*argv, "--link-radius", "0.02"]
    assert main(free) == 0 and "stop: completed" in capsys.readouterr().out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the toolbox's plot backend
        assert main(["plot", str(log_path), "-o", str(tmp_path / "run.png")]) == 0
    assert (tmp_path / "run.png").stat().st_size > 10_000  # the file's arm, drawn
    # a wall at x = 1.03 m: the gripper's far end is 0.99 m out at the start, 1.01-1.04 m at
    # states 1-4 (within the clearance of it from the first move on)
    wall = [*argv, "--obstacle", "box:1.03,-1,0,2,1,2", "--link-radius", "0.02"]
    assert main(wall) == 0
    out = capsys.readouterr().out
    assert "stop: collision" in out and "link6" in out  # named by the file's body
    log = read_log(log_path)
    assert log.stop_reason == "collision" and log.meta["robot"] == "puma560"
    assert np.all(np.isfinite(log.ee_positions))
