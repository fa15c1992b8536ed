"""Fault class 3 of the second campaign: every request is sized before work starts.

Dense durations, via periods and settle times, the rows of a log, seeds and jobs of the
study, the panels and frames of ``plot``, the ``--video`` target: each is estimated from the
request and refused (or capped, with a note) before anything runs or is written.
"""

from __future__ import annotations

import os
import tracemalloc

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from faults_helpers import assert_clean_error, run_cli
from log_records import make_log
from vqtam.cli import main
from vqtam.robot import read_log, write_log
from vqtam.robot.files.journal import journal_path
from vqtam.robot.files.log import ReproductionLog

pytestmark = pytest.mark.kernels


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    pytest.importorskip("roboticstoolbox")  # taught on the simulated PUMA: the robot extra
    folder = tmp_path_factory.mktemp("sizes")
    traj = folder / "eight.csv"
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(traj)]) == 0
    model = folder / "model.npz"
    assert main(["fit", str(traj), "--cyclic", "-o", str(model)]) == 0
    return model


def _log(n=3, nj=6, seed=0) -> ReproductionLog:
    return make_log(n, nj, seed)


def _nothing_beside(folder, *names):
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


# ------------------------------------------------------------------ reproduce requests
@pytest.mark.parametrize(
    "extra, flag",
    [
        (["--dense", "per_step", "--duration", "1e9"], "--duration"),
        (["--dense", "per_step", "--duration", "1e12"], "--duration"),
        (["--dense", "via_points", "--via-period", "1e12"], "--via-period"),
        (["--dense", "via_points", "--via-period", "1e12", "--duration", "1"], "--via-period"),
        (["--plant", "mujoco", "--settle-time", "1e12"], "--settle-time"),
        (["--plant", "dynamic", "--settle-time", "1e12"], "--settle-time"),
    ],
)
def test_a_reproduction_too_large_is_refused_before_the_journal(tmp_path, model_file, extra, flag):
    out = tmp_path / "c.csv"
    rc, _, err, peak = run_cli("reproduce", model_file, "-o", out, *extra)
    line = assert_clean_error(rc, err, flag, "available", peak=peak)
    assert "needs about" in line and ("shorter" in line or "few seconds" in line), line
    _nothing_beside(tmp_path)  # no log, no empty journal


def test_the_loop_itself_sizes_its_run_before_the_journal(tmp_path):
    """The API too (reproduce without the CLI): refused before anything is written."""
    from robot_faults import Replay
    from vqtam.robot import KinematicPuma, get_eight, reproduce

    model = Replay(get_eight("vertical_gerono").cycle)
    with pytest.raises(ValueError, match=r"steps x 6 joints need about .* fewer steps"):
        reproduce(model, KinematicPuma(0.5), model.start(), 10**15, log_path=tmp_path / "c.csv")
    _nothing_beside(tmp_path)


def test_a_memory_error_during_the_run_is_not_exit_0(tmp_path, model_file, monkeypatch):
    from vqtam.robot import reference

    class NoMemory:
        def first(self):
            raise MemoryError

        next = first

    monkeypatch.setattr(reference, "_stepper", lambda *args: NoMemory())
    out = tmp_path / "c.csv"
    rc, _, err, _ = run_cli("reproduce", model_file, "-o", out, "--steps", "4")
    assert_clean_error(rc, err, "out of memory", out)
    assert read_log(out).n_steps == 0 and not journal_path(out).exists()


# ------------------------------------------------------------------ read_log
def test_read_log_needs_less_memory_than_the_file(tmp_path):
    path = tmp_path / "run.csv"
    write_log(_log(n=20_000), path)
    size = path.stat().st_size
    tracemalloc.start()
    try:
        log = read_log(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert log.n_steps == 20_000
    assert peak < 1.0 * size, f"{peak:,} bytes for a {size:,}-byte log ({peak / size:.1f}x)"


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(n=st.integers(0, 40), nj=st.integers(1, 7), seed=st.integers(0, 2**16))
def test_read_log_round_trips_any_size(tmp_path, n, nj, seed):
    path = tmp_path / "run.csv"
    log = _log(n=n, nj=nj, seed=seed)
    write_log(log, path)
    back = read_log(path)
    assert back.n_steps == n and back.n_joints == nj
    assert np.array_equal(back.setpoints, log.setpoints)
    assert np.array_equal(back.ee_positions, log.ee_positions)


def test_a_log_beyond_the_memory_is_refused_before_reading(tmp_path, monkeypatch):
    from vqtam.robot import logfile

    path = tmp_path / "run.csv"
    write_log(_log(n=200), path)
    monkeypatch.setattr(logfile, "available_memory", lambda: 1 << 20)
    with pytest.raises(ValueError, match="MB is available"):
        read_log(path)


# ------------------------------------------------------------------ paper
@pytest.mark.parametrize("seeds", ["100000000", "17281", "10000000000000000000000"])
def test_paper_seeds_beyond_a_day_are_refused_at_once(tmp_path, seeds):
    pytest.importorskip("joblib")
    rc, _, err, peak = run_cli("paper", "--out", tmp_path / "rep", "--seeds", seeds)
    assert_clean_error(rc, err, "--seeds", "fewer seeds", peak=peak)
    assert peak < 8 << 20
    _nothing_beside(tmp_path)


def test_paper_jobs_are_capped_at_the_cores_with_a_note(tmp_path, monkeypatch):
    pytest.importorskip("joblib")
    from vqtam import study

    seen = {}

    def fake_run_study(settings, n_jobs, **kw):
        seen["n_jobs"] = n_jobs
        raise ConnectionError("stop here")  # the study itself is not the point

    monkeypatch.setattr(study, "run_study", fake_run_study)
    rc, _, err, _ = run_cli("paper", "--out", tmp_path / "rep", "--jobs", "10000", "--quick")
    cores = os.cpu_count() or 1
    assert seen["n_jobs"] == cores
    assert f"--jobs 10000: capped at the {cores} cores" in err


# ------------------------------------------------------------------ plot
@pytest.mark.parametrize("flag, most", [("--states", 36), ("--gif", 240)])
def test_plot_of_a_long_log_is_subsampled_with_a_note(tmp_path, monkeypatch, flag, most):
    from vqtam.robot import figures

    path = tmp_path / "run.csv"
    write_log(_log(n=2000), path)
    drawn = {}

    def plot_states(traj, **kw):
        drawn["n"] = len(traj)
        return _empty_figure()

    def animate(traj, path, **kw):
        drawn["n"] = len(traj)
        path.write_bytes(b"GIF89a")

    monkeypatch.setattr(figures, "plot_states", plot_states, raising=True)
    monkeypatch.setattr(figures, "animate", animate, raising=True)
    out = tmp_path / ("s.png" if flag == "--states" else "s.gif")
    rc, _, err, _ = run_cli("plot", path, flag, out)
    assert rc == 0, err
    assert drawn["n"] == most
    assert f"{flag}: 2001 states" in err and len(err.strip().splitlines()) == 1


def _empty_figure():
    from matplotlib.figure import Figure

    return Figure(figsize=(1, 1))


# ------------------------------------------------------------------ --video
@pytest.mark.parametrize(
    "plant, video, words",
    [
        ("kinematic", "run.gif", ["--video", "mujoco"]),
        ("mujoco", "run.avi", ["--video", ".gif or .mp4"]),
        ("mujoco", "missing/run.gif", ["--video", "does not exist"]),
    ],
)
def test_video_options_are_checked_before_the_run(tmp_path, model_file, plant, video, words):
    if plant == "mujoco":
        pytest.importorskip("mujoco")
    out = tmp_path / "c.csv"
    rc, _, err, _ = run_cli(
        "reproduce", model_file, "-o", out, "--plant", plant, "--video", tmp_path / video
    )
    assert_clean_error(rc, err, *words)
    assert not out.exists()  # refused before the run: no log
