"""``--robot-file`` for real (issue 16, item 5): package:// meshes resolved, rtb-data's own
URDFs loaded, joints without a range refused, plant options applied or refused, and the file's
arm logged, summarised and plotted as itself (it used to be logged as the PUMA 560)."""

from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import rtbdata  # noqa: E402

from vqtam.cli import main  # noqa: E402
from vqtam.io import write_trajectory  # noqa: E402
from vqtam.robot import read_log  # noqa: E402
from vqtam.robot.plants.mujoco import plant_from_file  # noqa: E402
from vqtam.robot.plants.mujoco.packages import resolve_packages  # noqa: E402

XACRO = Path(rtbdata.__file__).parent / "xacro"
IIWA = XACRO / "kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf"
URDFS = {
    "abb_irb140": (XACRO / "abb_irb140_description/urdf/irb140.urdf", 6),
    "kuka_lbr_iiwa_14_r820": (IIWA, 7),
    "kuka_kr16_2": (XACRO / "kuka_description/kuka_kr16/urdf/kr16_2.urdf", 6),
}


@pytest.mark.parametrize("name", sorted(URDFS))
def test_rtb_datas_own_urdfs_load(name):
    path, n = URDFS[name]
    with pytest.raises(ValueError, match=f"'{name}' has no usable torque limits.*effort: 0, 0"):
        plant_from_file(path)  # their URDFs say effort="0": a placeholder, refused
    plant = plant_from_file(path, torque_limits=None)  # no limits, asked for explicitly
    assert plant.n_joints == n and plant.robot_name == name and len(plant.joint_names) == n
    assert plant.robot is not None and plant.robot.n == n  # kinematics for the supervisor


def test_package_paths_resolve_from_a_package_path(tmp_path):
    pkgs = tmp_path / "pkgs" / "mypkg" / "meshes"
    pkgs.mkdir(parents=True)
    (pkgs / "box.stl").write_bytes(
        (XACRO / "kuka_description/kuka_kr16/meshes/kr16_2/collision/link_1.stl").read_bytes()
    )
    urdf = tmp_path / "elsewhere" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text('<robot><mesh filename="package://mypkg/meshes/box.stl"/></robot>')
    with pytest.raises(ValueError, match=r"package://mypkg/meshes/box.stl is not a file") as e:
        resolve_packages(urdf)
    assert "\n" not in str(e.value)
    text = resolve_packages(urdf, [tmp_path / "pkgs"])
    assert str(pkgs / "box.stl") in text and "package://" not in text


def test_an_mjcf_hinge_without_a_range_is_refused(tmp_path):
    xml = tmp_path / "arm.xml"
    xml.write_text(
        """<mujoco><worldbody><body name="l1"><joint name="shoulder" type="hinge"/>
        <geom type="capsule" size="0.05 0.2" mass="1"/></body></worldbody>
        <actuator><motor joint="shoulder"/></actuator></mujoco>"""
    )
    with pytest.raises(ValueError, match="joint 'shoulder' has no range") as e:
        plant_from_file(xml)
    assert "\n" not in str(e.value)


@pytest.fixture(scope="module")
def iiwa_model(tmp_path_factory):
    folder = tmp_path_factory.mktemp("iiwa")
    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    z = 0 * t
    traj = np.stack(
        [0.3 * np.sin(t), 0.3 + 0.2 * np.cos(t), z, -0.8 + 0.1 * np.sin(2 * t), z, 0.5 + z, z],
        axis=1,
    )
    write_trajectory(folder / "t.csv", traj)
    assert main(["fit", str(folder / "t.csv"), "--cyclic", "-o", str(folder / "m.npz")]) == 0
    return folder / "m.npz"


@pytest.mark.kernels
def test_a_file_arm_is_logged_summarised_and_plotted_as_itself(iiwa_model, tmp_path, capsys):
    log_path = tmp_path / "run.csv"
    argv = ["reproduce", str(iiwa_model), "-o", str(log_path), "--plant", "mujoco"]
    argv += ["--robot-file", str(IIWA), "--steps", "3", "--settle-time", "0.2"]
    argv += ["--torque-limits", "none"]  # its URDF's effort="0" is a placeholder
    argv += ["--max-speed-deg", ",".join(["90"] * 7)]  # the file arm's 7 joints, not the PUMA's 6
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "on the mujoco kuka_lbr_iiwa_14_r820" in out
    log = read_log(log_path)
    assert log.meta["robot"] == "kuka_lbr_iiwa_14_r820" and len(log.meta["joints"]) == 7
    assert log.meta["robot_file"] == str(IIWA) and np.all(np.isfinite(log.ee_positions))
    assert main(["plot", str(log_path), "-o", str(tmp_path / "run.png")]) == 0
    assert (tmp_path / "run.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "option",
    [
        ["--payload", "2"],
        ["--friction"],
        ["--torque-scale", "0.5"],
        ["--mass-error-pct", "10"],
        ["--inertia-error-pct", "10"],
    ],
)
def test_a_plant_option_the_file_arm_cannot_apply_is_refused(option, iiwa_model, tmp_path, capsys):
    argv = ["reproduce", str(iiwa_model), "-o", str(tmp_path / "r.csv"), "--plant", "mujoco"]
    argv += ["--robot-file", str(IIWA), *option]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert option[0] in err and "not applied to a --robot-file arm" in err
    assert err.count("\n") == 1


@pytest.mark.kernels
def test_an_obstacle_on_a_file_arm_stops_it_on_its_own_geometry(iiwa_model, tmp_path, capsys):
    log_path = tmp_path / "run.csv"
    argv = ["reproduce", str(iiwa_model), "-o", str(log_path), "--plant", "mujoco"]
    argv += ["--robot-file", str(IIWA), "--steps", "3", "--settle-time", "0.2"]
    argv += ["--obstacle", "box:0.3,-1,0,1,1,2", "--link-radius", "0.02"]  # a wall at x = 0.3
    argv += ["--torque-limits", "320,320,176,176,110,40,40"]  # KUKA's data sheet (N m)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "stop: collision" in out and "link_" in out  # named by the file's link
    assert read_log(log_path).stop_reason == "collision"


def test_a_robot_name_beside_a_robot_file_is_refused(iiwa_model, tmp_path, capsys):
    argv = ["reproduce", str(iiwa_model), "-o", str(tmp_path / "r.csv"), "--plant", "mujoco"]
    argv += ["--robot-file", str(IIWA), "--robot", "Panda"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--robot Panda and --robot-file" in err and err.count("\n") == 1


@pytest.mark.kernels
def test_the_cli_gives_a_file_arm_encoders(iiwa_model, tmp_path, capsys):
    """--encoder-counts quantises the file arm's joints as the PUMA's encoders; a noise alone,
    or encoders for the PUMA (which has its own), is refused in one line."""
    base = ["reproduce", str(iiwa_model), "--plant", "mujoco", "--robot-file", str(IIWA)]
    base += ["--steps", "2", "--settle-time", "0.2", "--torque-limits", "none"]
    coarse = 2 * np.pi / 360.0  # 360 counts per revolution: 1 deg per count
    log_path = tmp_path / "run.csv"
    argv = [*base, "--encoder-counts", "360", "--encoder-noise-counts", "0", "-o", str(log_path)]
    assert main(argv) == 0
    q = read_log(log_path).measured
    assert np.allclose(q / coarse, np.round(q / coarse), atol=1e-9)  # on the counts' grid
    capsys.readouterr()
    assert main([*base, "--encoder-noise-counts", "0.5", "-o", str(tmp_path / "n.csv")]) == 2
    err = capsys.readouterr().err
    assert "--encoder-noise-counts" in err and "--encoder-counts" in err and err.count("\n") == 1
    puma = ["reproduce", str(iiwa_model), "--plant", "mujoco", "--encoder-counts", "360"]
    assert main([*puma, "-o", str(tmp_path / "p.csv")]) == 2
    assert "--robot-file arm only" in capsys.readouterr().err
