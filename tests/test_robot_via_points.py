"""Cartesian via points: the file format, the IK along them, one-line errors naming the point."""

import re

import numpy as np
import pytest

from vqtam.cli import main
from vqtam.io import read_trajectory
from vqtam.robot import (
    UnreachableError,
    ee_positions,
    ik_path,
    joint_via_points,
    place_eight,
    read_via_points,
    resolve_arm,
)
from vqtam.robot.plants.arms import nominal_pose


def _tool(robot):
    model = resolve_arm(robot)
    return np.asarray(model.fkine(nominal_pose(model)).t)


def test_a_file_with_a_header_comments_and_degrees(tmp_path):
    f = tmp_path / "v.csv"
    f.write_text(
        "# the tool path\nx_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n"
        "0.4,0.0,0.5,180,0,0   # first\n\n0.4,0.1,0.5,180,0,90\n"
    )
    pts, rpy = read_via_points(f)
    assert np.allclose(pts, [[0.4, 0, 0.5], [0.4, 0.1, 0.5]])
    assert np.allclose(rpy, np.deg2rad([[180, 0, 0], [180, 0, 90]]))
    g = tmp_path / "plain.csv"
    g.write_text("0.4,0.0,0.5\n0.4,0.1,0.5\n")
    pts2, rpy2 = read_via_points(g)
    assert np.array_equal(pts2, pts) and rpy2 is None


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "no via points"),
        ("x,y,z\n", "a header but no via points"),
        ("0.1,0.2\n", "2 columns; expected 3"),
        ("0.1,0.2,0.3\n0.1,0.2\n", ":2: 2 values, expected 3"),
        ("0.1,abc,0.3\n", ":1: 'abc' is not a number"),
        ("0.1,nan,0.3\n", "not a finite number"),
        ("a,b,c\n0,0,0\n", "header 'a,b,c' is not x,y,z"),
    ],
)
def test_bad_files_name_the_line(tmp_path, text, message):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        read_via_points(f)
    assert "\n" not in str(info.value) and str(f) in str(info.value)


@pytest.mark.parametrize("robot", ["Panda", "UR5"])
def test_joint_via_points_reach_each_point_in_order(robot):
    rng = np.random.default_rng(0)
    pts = _tool(robot) + np.cumsum(rng.uniform(-0.04, 0.04, (6, 3)), axis=0)
    q = joint_via_points(robot, pts)
    assert q.shape == (6, resolve_arm(robot).n)
    assert np.abs(ee_positions(q, resolve_arm(robot)) - pts).max() < 1e-6
    assert np.abs(np.diff(q, axis=0)).max() < np.deg2rad(30)  # small moves, small steps


def test_an_orientation_is_kept():
    model = resolve_arm("Panda")
    R0 = np.asarray(model.fkine(nominal_pose(model)).R)
    from spatialmath import SE3

    rpy = SE3.Rt(R0, [0, 0, 0]).rpy(order="zyx")
    pts = _tool("Panda") + np.array([[0.0, 0.05, 0.0]])
    q = joint_via_points("Panda", pts, [rpy])
    assert np.allclose(np.asarray(model.fkine(q[0]).R), R0, atol=1e-6)


def test_a_point_inside_the_workspace_is_solved_one_beyond_is_named():
    centre = _tool("Panda")
    ik_path("Panda", [centre + np.array([0.1, 0, 0])])  # inside the workspace: solved
    far = centre + np.array([1.5, 0.0, 0.0])
    with pytest.raises(UnreachableError, match=r"via point 1 \(1\.984, 0\.000, 0\.413\) m"):
        ik_path("Panda", [centre + np.array([0.1, 0, 0]), far])


def test_continuity_and_limit_margin_at_their_boundary():
    start = _tool("UR5")
    pts = [start + np.array([0.0, 0.10, 0.0])]
    q = ik_path("UR5", pts)
    step = np.abs(q[0] - nominal_pose(resolve_arm("UR5"))).max()
    ik_path("UR5", pts, max_step=step * 1.01)
    with pytest.raises(UnreachableError, match="not reachable continuously.*joint"):
        ik_path("UR5", pts, max_step=step * 0.99)
    with pytest.raises(UnreachableError, match="within its joint limits: joint"):
        ik_path("UR5", pts, limit_margin=np.deg2rad(89.0))


def test_an_eight_too_big_for_the_arm_names_the_state():
    with pytest.raises(UnreachableError, match="eight 'horizontal_bernoulli' does not fit") as e:
        place_eight("UR3", "horizontal_bernoulli", scale=3.0)
    assert "state of eight 'horizontal_bernoulli'" in str(e.value)


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_teaches_cartesian_via_points(tmp_path, capsys):
    f = tmp_path / "via.csv"
    pts = _tool("Panda") + np.array([[0, 0, 0], [0, 0.05, 0.02], [0.03, 0.08, 0.0]])
    f.write_text("x,y,z\n" + "".join(",".join(f"{v:.4f}" for v in p) + "\n" for p in pts))
    code, out, err = _run(
        capsys, "teach", "--robot", "panda", "--via", f, "-o", tmp_path / "t.csv"
    )
    assert code == 0, err
    assert "taught 3 via points of 3 Cartesian via points" in out and "Panda" in out
    traj, _ = read_trajectory(tmp_path / "t.csv")
    fk = ee_positions(traj, resolve_arm("Panda"))
    assert np.abs(fk - np.round(pts, 4)).max() < 0.02  # 0.5 deg tracking noise


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["teach", "--robot", "R2D2", "--eight", "saddle_3d"], "robot must be one of Puma560"),
        (["teach", "--robot", "urdf:UR5", "--eight", "saddle_3d"], "network"),
        (["teach", "--robot", "KR5", "--plant", "dynamic", "--eight", "saddle_3d"], "masses"),
        (["teach", "--robot", "UR5", "--via", "FAR"], r"via point 1 \(3\.000, 0\.000, 0\.500\)"),
        (["teach", "--robot", "UR5", "--via", "BAD"], "'oops' is not a number"),
        (["teach", "--robot", "UR5", "--via", "MISSING"], "No such file"),
        (["plot", "LOG7"], "pass robot="),
    ],
)
def test_cli_errors_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    (tmp_path / "far.csv").write_text("x,y,z\n-0.49,-0.11,0.43\n3.0,0.0,0.5\n")
    (tmp_path / "bad.csv").write_text("x,y,z\n0.1,oops,0.3\n")
    from vqtam.robot import ReproductionLog

    n = 3
    nan = np.full(7, np.nan)
    ReproductionLog(
        *(np.zeros((n, 7)),) * 2,
        *(np.zeros(n),) * 5,
        np.zeros((n, 3)),
        np.zeros((1, 7)),
        "completed",
        "ok",
        n,
        nan,
        nan,
        nan,
        meta={},
    ).save(tmp_path / "log7.csv")
    files = {
        "FAR": tmp_path / "far.csv",
        "BAD": tmp_path / "bad.csv",
        "MISSING": tmp_path / "none.csv",
        "LOG7": tmp_path / "log7.csv",
    }
    argv = [str(files.get(a, a)) for a in argv]
    if argv[0] == "teach":
        argv += ["-o", str(tmp_path / "o.csv")]
    code, _, err = _run(capsys, *argv)
    assert code == 2
    assert err.count("\n") == 1, err
    assert re.search(message, err), err
