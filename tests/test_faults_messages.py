"""Fault class 4 of the second campaign: errors are one line, and echo a readable part only.

A plant fault while teaching, an obstacle of 1e308 m, a 20 MB comment line, a deeply nested
JSON value, a UTF-16 via-point file: one line each, naming the file or the option, with the
user's input cut by :func:`vqtam.io.safe.shorten`.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from faults_helpers import assert_clean_error, run_cli
from vqtam.io.safe import MAX_ECHO, MAX_LINE, shorten, shorten_line
from vqtam.robot import KinematicPuma, get_eight, parse_obstacle, read_log, write_log
from vqtam.robot.loop.teach import TeachingFault, teach
from vqtam.robot.paths.via_points import read_via_points
from vqtam.robot.plants.obstacles import MAX_EXTENT_M

EIGHT = get_eight("vertical_gerono")


# ------------------------------------------------------------------ the helpers
@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=2000), limit=st.integers(10, 200))
def test_shorten_is_one_line_of_bounded_length(text, limit):
    out = shorten(text, limit)
    assert "\n" not in out and "\r" not in out
    assert len(out) <= limit + 40
    if len(text) <= limit and text == " ".join(text.split()):
        assert out == text


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=5000))
def test_shorten_line_keeps_every_line_readable(text):
    out = shorten_line(text)
    assert len(out.splitlines()) <= 1
    assert len(out) <= MAX_LINE + 10


def test_shorten_survives_values_too_deep_to_show():
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    assert "too deep" in shorten(deep) and len(shorten(deep)) <= MAX_ECHO + 40


# ------------------------------------------------------------------ teach on a plant fault
class FaultyArm(KinematicPuma):
    def __init__(self, exc, at=2):
        super().__init__(0.5, random_state=0)
        self.exc, self.at, self.n = exc, at, 0

    def command(self, setpoint):
        self.n += 1
        if self.n > self.at:
            raise self.exc
        super().command(setpoint)


@pytest.mark.parametrize(
    "exc",
    [FloatingPointError("overflow encountered in multiply"), RuntimeError("drive fault")],
)
def test_teach_names_the_via_point_of_a_plant_fault(exc):
    with pytest.raises(TeachingFault, match=r"teaching via point 2: the plant stopped") as info:
        teach(FaultyArm(exc), EIGHT.joints)
    assert info.value.via_point == 2 and info.value.__cause__ is exc


def test_teach_on_the_mujoco_plant_fault_is_one_line(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    from vqtam.robot.plants.mujoco import MujocoPlant, ProtectiveStop

    def stop(self, setpoint):
        raise ProtectiveStop("following_error", "joint 2 ended 3.1 deg from its setpoint")

    monkeypatch.setattr(MujocoPlant, "command", stop)
    out = tmp_path / "t.csv"
    rc, _, err, _ = run_cli("teach", "--eight", "vertical_gerono", "--plant", "mujoco", "-o", out)
    assert_clean_error(rc, err, "via point 0", "ProtectiveStop", "mujoco")
    assert not out.exists()


def test_teach_on_the_dynamic_plant_floating_point_error_is_one_line(tmp_path, monkeypatch):
    from vqtam.robot import dynamic

    def diverge(self, *args, **kwargs):
        raise FloatingPointError("overflow encountered in matmul")

    monkeypatch.setattr(dynamic.DynamicArm, "command", diverge)
    rc, _, err, _ = run_cli(
        "teach", "--eight", "vertical_gerono", "--plant", "dynamic", "-o", tmp_path / "t.csv"
    )
    assert_clean_error(rc, err, "via point 0", "FloatingPointError")


# ------------------------------------------------------------------ obstacles
@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.sampled_from([1e308, -1e308, 1e3, 1001.0, 5e-324]),
        ),
        min_size=4,
        max_size=4,
    )
)
def test_an_obstacle_spec_is_finite_and_bounded_or_refused(values):
    spec = "sphere:" + ",".join(repr(v) for v in values)
    try:
        sphere = parse_obstacle(spec)
    except ValueError as exc:
        assert "\n" not in str(exc)
    else:
        numbers = [*sphere.center, sphere.radius]
        assert all(np.isfinite(numbers)) and max(map(abs, numbers)) <= MAX_EXTENT_M


def test_a_huge_sphere_is_refused_on_the_command_line_before_the_model(tmp_path):
    rc, _, err, _ = run_cli(
        "reproduce", tmp_path / "nope.npz", "-o", tmp_path / "c.csv", "--obstacle",
        "sphere:0,0,0,1e308",
    )  # fmt: skip
    assert_clean_error(rc, err, "1e+308", "1000 m")


def test_an_obstacle_spec_of_a_megabyte_is_echoed_cut():
    with pytest.raises(ValueError) as info:
        parse_obstacle("sphere:" + "9" * 1_000_000)
    assert len(str(info.value)) < 300


# ------------------------------------------------------------------ logs that echo input
def _log(nj=2):
    from vqtam.robot.files.log import ReproductionLog

    z = np.zeros(2)
    return ReproductionLog(
        setpoints=np.zeros((2, nj)), measured=np.zeros((2, nj)), ee_positions=np.zeros((2, 3)),
        timestamps=z, step_time=z, model_time=z, supervisor_time=z, plant_time=z,
        initial_history=np.zeros((2, nj)), held_setpoint=np.full(nj, np.nan),
        rejected_setpoint=np.full(nj, np.nan), rejected_measurement=np.full(nj, np.nan),
        stop_reason="completed", stop_message="", stop_step=2, meta={},
    )  # fmt: skip


@pytest.mark.parametrize(
    "line",
    [
        "# stop_message: " + '"' + "x" * 20_000_000,  # 20 MB, not JSON (no closing quote)
        "# meta: " + "[" * 100_000 + "]" * 100_000,  # deep JSON
        "# meta: " + json.dumps({"k": "y" * 5_000_000}) + "}",  # damaged, long
    ],
    ids=["20MB", "deep", "long-json"],
)
def test_a_damaged_comment_line_is_echoed_cut(tmp_path, line):
    path = tmp_path / "log.csv"
    write_log(_log(), path)
    text = path.read_text().splitlines()
    text.insert(3, line)
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError) as info:
        read_log(path)
    assert str(path) in str(info.value) and len(str(info.value)) < 600
    rc, _, err, _ = run_cli("plot", path)
    assert_clean_error(rc, err, path)
    assert len(err) < MAX_LINE + 100


def test_a_cli_error_line_is_cut_whatever_raised_it(tmp_path):
    huge = "a" * 1_000_000
    rc, _, err, _ = run_cli("fit", tmp_path / huge[:200], "-o", tmp_path / "m.npz")
    assert rc == 2 and len(err) < MAX_LINE + 100
    rc, _, err, _ = run_cli("rollout", "--steps", huge)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and len(err) < MAX_LINE + 100


# ------------------------------------------------------------------ encodings
@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "latin-1"])
def test_a_via_point_file_not_in_utf8_names_the_file(tmp_path, encoding):
    path = tmp_path / "points.csv"
    path.write_bytes("x,y,z\n0.4,0.0,0.4 # é\n".encode(encoding))
    with pytest.raises(ValueError, match="not UTF-8") as info:
        read_via_points(path)
    assert str(path) in str(info.value)
    rc, _, err, _ = run_cli("teach", "--via", path, "-o", tmp_path / "t.csv")
    assert_clean_error(rc, err, path, "UTF-8")
