"""The robot verbs: teach, reproduce, plot (in-process, through vqtam.cli.main)."""

import numpy as np
import pytest

from vqtam.cli import main
from vqtam.io import read_trajectory
from vqtam.robot import get_eight, read_log, write_joint_state_bag


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


pytestmark = pytest.mark.kernels  # fit and reproduce run the compiled kernels


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    traj = folder / "eight.csv"
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(traj)]) == 0
    model = folder / "model.npz"
    assert main(["fit", str(traj), "--cyclic", "-o", str(model)]) == 0
    return model


def test_teach_an_eight(tmp_path, capsys):
    code, out, _ = run(
        capsys, "teach", "--eight", "saddle_3d", "-o", tmp_path / "t.csv", "--seed", "3"
    )
    assert code == 0 and "taught 9 via points" in out
    traj, cols = read_trajectory(tmp_path / "t.csv")
    assert traj.shape == (9, 6) and cols[0] == "theta1_rad"
    assert np.abs(traj - get_eight("saddle_3d").joints).max() < np.deg2rad(3)
    code, out, _ = run(capsys, "teach", "--list")
    assert code == 0 and out.count("\n") == 4 and "horizontal_bernoulli" in out


def test_reproduce_and_plot(tmp_path, capsys, model_file):
    log_path = tmp_path / "run.csv"
    code, out, _ = run(
        capsys,
        "reproduce",
        model_file,
        "--eight",
        "vertical_gerono",
        "--steps",
        "16",
        "-o",
        log_path,
    )
    assert code == 0 and "stop: completed" in out and "NRMSE vs vertical_gerono" in out
    log = read_log(log_path)
    assert log.n_steps == 16 and log.meta["eight"] == "vertical_gerono"
    code, out, _ = run(
        capsys, "plot", log_path, "--states", tmp_path / "s.png", "--gif", tmp_path / "r.gif"
    )
    assert code == 0
    for name in ("run.png", "s.png", "r.gif"):
        assert (tmp_path / name).stat().st_size > 1000


def test_reproduce_on_the_dynamic_plant_with_an_obstacle(tmp_path, capsys, model_file):
    code, out, _ = run(
        capsys,
        "reproduce",
        model_file,
        "--plant",
        "dynamic",
        "--payload",
        "2",
        "--settle-time",
        "0.5",
        "--obstacle",
        "floor:z=0.35",
        "-o",
        tmp_path / "run.npz",
    )
    assert code == 0 and "stop: collision" in out
    assert read_log(tmp_path / "run.npz").stop_reason == "collision"


def test_teach_from_a_bag(tmp_path, capsys):
    q = np.random.default_rng(0).uniform(-1, 1, (6, 6))
    write_joint_state_bag(tmp_path / "demo", q, names=[f"j{k}" for k in range(6)])
    code, out, _ = run(
        capsys, "teach", "--bag", tmp_path / "demo", "--stride", "2", "-o", tmp_path / "b.csv"
    )
    assert code == 0 and "recorded 3 states" in out
    traj, cols = read_trajectory(tmp_path / "b.csv")
    assert np.array_equal(traj, q[::2]) and cols[0] == "j0_rad"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["teach", "-o", "x.csv"],
            "give exactly one of --eight NAME, --csv FILE, --via FILE, --bag BAG",
        ),
        (["teach", "--eight", "circle", "-o", "x.csv"], "eight must be one of"),
        (["teach", "--bag", "nowhere", "-o", "x.csv"], "bag nowhere does not exist"),
        (["teach", "--csv", "BAD.csv", "-o", "x.csv"], "is not a number"),
        (["teach", "--csv", "FIVE.csv", "-o", "x.csv"], "has 5 columns; the Puma560 needs 6"),
        (["teach", "--bag", "JUNK", "-o", "x.csv"], "is not a readable ROS bag"),
        (
            ["reproduce", "MODEL", "--obstacle", "cube:1", "-o", "r.csv"],
            "unknown obstacle spec 'cube:1'",
        ),
        (["reproduce", "MODEL", "--initial", "FIVE.csv", "-o", "r.csv"], "initial_history must"),
        (["plot", "missing.csv"], "does not exist"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(
    tmp_path, capsys, model_file, monkeypatch, argv, message
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "BAD.csv").write_text("a,b,c,d,e,f\n1,2,x,4,5,6\n")
    (tmp_path / "FIVE.csv").write_text("a,b,c,d,e\n1,2,3,4,5\n0,0,0,0,0\n")
    (tmp_path / "JUNK").write_bytes(b"\x00junk")
    argv = [model_file if a == "MODEL" else a for a in argv]
    argv = [str(tmp_path / a) if a in ("BAD.csv", "FIVE.csv", "JUNK") else a for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_unknown_plant_is_an_argparse_error(capsys, model_file):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", str(model_file), "--plant", "hydraulic", "-o", "r.csv"])
    assert exc.value.code == 2
    assert "invalid choice: 'hydraulic'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "plant,option",
    [
        ("mujoco", ["--controller", "pd_gravity"]),
        ("mujoco", ["--tracking-std-deg", "1.0"]),
        ("kinematic", ["--settle-time", "0.2"]),
        ("kinematic", ["--payload", "2"]),
        ("dynamic", ["--torque-scale", "0.5"]),
        ("dynamic", ["--tracking-std-deg", "1.0"]),
    ],
)
def test_a_plant_option_the_plant_does_not_apply_is_refused(
    tmp_path, capsys, model_file, plant, option
):
    # before: silently dropped (issue 16, item 5: applied or refused, never dropped)
    log = tmp_path / "run.csv"
    code, _, err = run(capsys, "reproduce", model_file, "--plant", plant, *option, "-o", log)
    assert code == 2 and option[0] in err and f"not applied by the {plant} plant" in err
    assert err.count("\n") == 1 and not log.exists()
