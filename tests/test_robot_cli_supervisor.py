"""The supervisor's options of ``vqtam reproduce``: validation, units, each rule at its boundary.

Each option is parsed by the real parser and turned into the :class:`Supervisor` the verb
runs (``supervisor_from_args``); every rule is then run once built to pass and once built to
stop, the two cases a hair either side of the option's value.
"""

import time

import numpy as np
import pytest

from robot_faults import FaultDriver, Replay
from vqtam.cli import build_parser, main
from vqtam.cli.supervisor_options import supervisor_from_args
from vqtam.robot import KinematicPuma, Measurement, get_eight, reproduce
from vqtam.robot.plants.kinematics import ee_positions
from vqtam.robot.safety.supervisor import PUMA560_JOINT_SPEED

EIGHT = get_eight("vertical_gerono")
DEG = np.pi / 180


def sup_from(*argv, n_joints=6):
    args = build_parser().parse_args(["reproduce", "m.npz", "-o", "x.csv", *map(str, argv)])
    return supervisor_from_args(args, [], n_joints)


def run(sup, plant=None, fault=None, at=0, n_steps=6, obstacles=()):
    model = Replay(EIGHT.cycle)
    drv = FaultDriver(plant or KinematicPuma(0.5, random_state=1), fault, at=at)
    if obstacles:
        sup.obstacles = tuple(obstacles)
    return reproduce(model, drv, model.start(), n_steps, sup), drv


# ---------------------------------------------------------------------------- validation
BAD = [
    (["--timeout", "0"], "--timeout", "expected a number > 0 (seconds), 'off'"),
    (["--timeout", "-1"], "--timeout", "expected a number > 0"),
    (["--command-timeout", "soon"], "--command-timeout", "expected a number > 0 (seconds)"),
    (["--max-speed-deg", "-5"], "--max-speed-deg", "expected deg/s > 0"),
    (["--max-speed-deg", "fast"], "--max-speed-deg", "'auto', 'puma' or 'off'"),
    (["--max-speed-deg", "1,2"], "--max-speed-deg", "expected one number or 6"),
    (["--sweep-spacing-mm", "0"], "--sweep-spacing-mm", "expected a number > 0 (mm)"),
    (["--frozen-readings", "0"], "--frozen-readings", "expected a whole number >= 1, 'off'"),
    (["--frozen-readings", "1.5"], "--frozen-readings", "expected a whole number >= 1"),
    (["--frozen-motion-deg", "nan"], "--frozen-motion-deg", "expected a number > 0 (degrees)"),
    (["--max-tracking-error-deg", "-1"], "--max-tracking-error-deg", "(degrees), 'off'"),
    (["--echo-readings", "0"], "--echo-readings", "expected a whole number >= 1, 'auto', 'off'"),
    (["--max-following-error-deg", "0"], "--max-following-error-deg", "(degrees), 'off'"),
    (["--dense", "spline"], "--dense", "invalid choice"),
    (["--dense", "via_points", "--via-period", "0"], "--via-period", "(seconds)"),
    (["--dense", "per_step", "--duration", "-1"], "--duration", "(seconds)"),
    (["--dense", "via_points"], "--dense via_points", "needs --via-period"),
    (["--dense", "per_step", "--steps", "3"], "--steps", "give --duration"),
    (["--duration", "1"], "--duration", "need --dense"),
]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(d / "eight.csv")]) == 0
    assert main(["fit", str(d / "eight.csv"), "--cyclic", "-o", str(d / "model.npz")]) == 0
    return d / "model.npz"


@pytest.mark.parametrize(("argv", "option", "expected"), BAD, ids=[" ".join(b[0]) for b in BAD])
def test_a_bad_option_is_one_line_naming_it_exit_2(
    tmp_path, capsys, model_file, argv, option, expected
):
    try:
        code = main(["reproduce", str(model_file), "-o", str(tmp_path / "r.csv"), *argv])
    except SystemExit as exc:  # argparse: the usage, then one error line
        code = exc.code
    err = capsys.readouterr().err
    line = err.strip().splitlines()[-1]
    assert code == 2 and "Traceback" not in err and line.startswith("vqtam reproduce: error: ")
    assert option in line and expected in line
    assert not (tmp_path / "r.csv").exists()


def test_units_at_the_edge_radians_and_metres_inside():
    sup = sup_from(
        "--max-speed-deg",
        "90",
        "--sweep-spacing-mm",
        "5",
        "--frozen-motion-deg",
        "2",
        "--max-tracking-error-deg",
        "3",
        "--command-timeout",
        "4",
        "--echo-readings",
        "2",
        "--frozen-readings",
        "3",
    )
    assert sup.max_joint_speed == pytest.approx(90 * DEG)
    assert sup.sweep_spacing == pytest.approx(0.005)
    assert sup.frozen_motion == pytest.approx(2 * DEG)
    assert sup.max_tracking_error == pytest.approx(3 * DEG)
    assert (sup.command_timeout, sup.echo_readings, sup.frozen_readings) == (4.0, 2, 3)
    per_joint = sup_from("--max-speed-deg", "10,20,30,40,50,60").max_joint_speed
    assert np.allclose(per_joint, np.deg2rad([10, 20, 30, 40, 50, 60]))
    assert np.array_equal(sup_from("--max-speed-deg", "puma").max_joint_speed, PUMA560_JOINT_SPEED)
    off = sup_from(
        "--timeout",
        "off",
        "--command-timeout",
        "off",
        "--max-speed-deg",
        "off",
        "--frozen-readings",
        "off",
        "--echo-readings",
        "off",
        "--no-swept",
        "--no-timestamp-check",
    )
    assert off.timeout is None and off.command_timeout is None and off.max_joint_speed is None
    assert off.frozen_readings is None and off.echo_readings is None
    assert not off.swept and not off.check_timestamps


def test_the_defaults_are_the_librarys():
    from vqtam.robot import Supervisor

    cli, lib = sup_from(), Supervisor(novelty_threshold="auto")
    for name in (
        "timeout",
        "command_timeout",
        "check_timestamps",
        "swept",
        "sweep_spacing",
        "max_joint_speed",
        "frozen_readings",
        "frozen_motion",
        "max_tracking_error",
        "echo_readings",
    ):
        assert getattr(cli, name) == getattr(lib, name), name


# ---------------------------------------------------------------------------- boundaries
def _measured_speed_peak():
    log, _ = run(sup_from("--max-speed-deg", "off"), KinematicPuma(0.5, random_state=1))
    q = np.vstack([log.initial_history[-1], log.measured])
    t = np.r_[log.timestamps[0] - 1.0, log.timestamps]
    return (np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]).max()


@pytest.mark.parametrize("over", [False, True])
def test_max_speed_deg_at_its_boundary(over):
    peak = np.rad2deg(_measured_speed_peak())  # deg/s, the free run's fastest joint
    limit = peak * (0.999 if over else 1.001)
    log, _ = run(sup_from("--max-speed-deg", f"{limit:.6f}"))
    assert (log.stop_reason == "speed") == over and log.completed != over


@pytest.mark.parametrize("over", [False, True])
def test_max_tracking_error_deg_at_its_boundary(over):
    free, _ = run(sup_from())
    worst = np.rad2deg(free.meta["max_tracking_error_seen"])
    bound = worst * (0.999 if over else 1.001)
    log, _ = run(sup_from("--max-tracking-error-deg", f"{bound:.9f}"))
    assert (log.stop_reason == "tracking") == over and log.completed != over


def frozen_from_start(driver, m):
    if not hasattr(driver, "frozen_q"):
        driver.frozen_q = driver.last_good.copy()
    return Measurement(driver.frozen_q.copy(), m.timestamp)


@pytest.mark.parametrize(("readings", "step"), [("1", 2), ("2", 3), ("off", None)])
def test_frozen_readings_counts_to_its_value(readings, step):
    log, _ = run(sup_from("--frozen-readings", readings), fault=frozen_from_start, at=3)
    if step is None:
        assert log.stop_reason != "frozen_measurement"
    else:
        assert log.stop_reason == "frozen_measurement" and log.stop_step == step


@pytest.mark.parametrize("over", [False, True])
def test_frozen_motion_deg_at_its_boundary(over):
    # a joint frozen while the first setpoint moves it by `move`: the bound a hair either side
    sup = sup_from("--frozen-motion-deg", "1.0", "--max-speed-deg", "off")
    plant = KinematicPuma(0.0)
    q0 = np.array(plant.read().q)
    sup.reset(plant, None, q0, None)
    assert sup.check_measurement(Measurement(q0, 0.0)) is None
    sp = q0 + (1.0 + (1e-6 if over else -1e-6)) * DEG * (np.arange(6) == 1)
    assert sup.check_setpoint(sp) is None
    stop = sup.check_measurement(Measurement(q0.copy(), 1.0))
    assert (stop is not None and stop.reason == "frozen_measurement") == over


def echo(driver, m):
    """A driver that returns the setpoint it was sent instead of its encoders."""
    return Measurement(driver.sent[-1][1].copy(), m.timestamp)


@pytest.mark.parametrize(("readings", "step"), [("1", 2), ("3", 4), ("off", None)])
def test_echo_readings_counts_exact_echoes(readings, step):
    log, _ = run(sup_from("--echo-readings", readings), fault=echo, at=3)
    if step is None:
        assert log.completed
    else:
        assert log.stop_reason == "echoed_measurement" and log.stop_step == step


def thin_sphere():
    a, b = EIGHT.cycle[3], EIGHT.cycle[4]
    p = ee_positions((a + b) / 2)
    return f"sphere:{p[0]},{p[1]},{p[2]},0.01"


@pytest.mark.parametrize(
    ("argv", "caught"),
    [
        ([], True),  # swept (default), spacing = the clearance
        (["--sweep-spacing-mm", "5"], True),
        (["--sweep-spacing-mm", "100000"], False),  # one sample: the endpoint only
        (["--no-swept"], False),
    ],
)
def test_the_swept_check_options(argv, caught):
    from vqtam.robot import parse_obstacle

    # the skeleton's sphere on the wrist centre's path (the mesh model: test_robot_geometry)
    sup = sup_from("--link-radius", "0.02", "--collision-geometry", "skeleton", *argv)
    assert sup.geometry == "skeleton"
    log, _ = run(
        sup, KinematicPuma(0.0, random_state=1), obstacles=[parse_obstacle(thin_sphere())]
    )
    assert (log.stop_reason == "collision") == caught and log.completed != caught
    if caught:
        assert log.stop_step == 3


class SlowRead(FaultDriver):
    delay = 0.1

    def read(self, timeout=None):
        time.sleep(self.delay)
        return super().read(timeout)


@pytest.mark.parametrize(("timeout", "stops"), [("0.3", False), ("0.05", True)])
def test_timeout_at_its_boundary(timeout, stops):
    drv = SlowRead(KinematicPuma(0.5, random_state=1))
    model = Replay(EIGHT.cycle)
    log = reproduce(model, drv, model.start(), 2, sup_from("--timeout", timeout))
    assert (log.stop_reason == "feedback_timeout") == stops and log.completed != stops


class SlowCommand(FaultDriver):
    delay = 0.1

    def command(self, setpoint):
        time.sleep(self.delay)
        super().command(setpoint)


@pytest.mark.parametrize(("timeout", "stops"), [("0.3", False), ("0.05", True)])
def test_command_timeout_at_its_boundary(timeout, stops):
    drv = SlowCommand(KinematicPuma(0.5, random_state=1))
    model = Replay(EIGHT.cycle)
    log = reproduce(model, drv, model.start(), 2, sup_from("--command-timeout", timeout))
    assert (log.stop_reason == "command_timeout") == stops and log.completed != stops


def repeated_timestamp(driver, m):
    return Measurement(m.q, driver.readings[-1].timestamp)


@pytest.mark.parametrize(("argv", "stops"), [([], True), (["--no-timestamp-check"], False)])
def test_the_timestamp_check_and_its_switch(argv, stops):
    log, _ = run(sup_from(*argv), fault=repeated_timestamp, at=3)
    assert (log.stop_reason == "stale_measurement") == stops and log.completed != stops


def test_max_following_error_deg_reaches_the_mujoco_plant(tmp_path, capsys, model_file):
    pytest.importorskip("mujoco")
    base = ["reproduce", str(model_file), "--plant", "mujoco", "--steps", "2"]
    # the eight's first setpoint ends within 0.1 deg of the MuJoCo servo's target: a bound
    # of 0.0001 deg trips the drive, 'off' never does
    code = main([*base, "--max-following-error-deg", "0.0001", "-o", str(tmp_path / "a.csv")])
    out = capsys.readouterr().out
    assert code == 0 and "stop: following_error" in out
    code = main([*base, "--max-following-error-deg", "off", "-o", str(tmp_path / "b.csv")])
    out = capsys.readouterr().out
    assert code == 0 and "stop: completed" in out


def test_the_options_are_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for option, unit in [
        ("--max-speed-deg", "deg/s"),
        ("--sweep-spacing-mm", "millimetres"),
        ("--frozen-motion-deg", "degrees"),
        ("--max-tracking-error-deg", "degrees"),
        ("--command-timeout", "seconds"),
        ("--max-following-error-deg", "degrees"),
        ("--timeout", "seconds"),
    ]:
        assert option in text and unit in text
