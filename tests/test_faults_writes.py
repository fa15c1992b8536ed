"""Fault class 1 of the second campaign: writes reach only what the user named.

The report folder's manifest is checked against the folder, the crash journal is created
exclusively and locked (one live run per log), a symlinked ``--out`` is refused, and an
output that defaults onto another is refused (:mod:`vqtam.io.safe`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from faults_helpers import assert_clean_error, run_cli
from log_records import make_log
from vqtam.io.safe import member_path
from vqtam.report import MARKER, Section, Table, check_out_dir, write_report
from vqtam.robot import read_log, write_log
from vqtam.robot.files.journal import JournalBusy, LogJournal, journal_path
from vqtam.robot.files.log import ReproductionLog

SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _write(out, tag="a"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_report(out, "T", [Section("S", tag, [Table("t", [{"x": 1}])])])


def _log(n=3, nj=2) -> ReproductionLog:
    return make_log(n, nj)


# ------------------------------------------------------------------------- manifests
_part = st.sampled_from(["..", ".", "", "victim.txt", "figures", "a", "x.png", "\\..", "/"])
_entries = st.lists(_part, min_size=1, max_size=5).map("/".join)


@SETTINGS
@given(
    entries=st.lists(
        st.one_of(_entries, st.text(max_size=30), st.sampled_from(["/abs/victim.txt"])),
        max_size=6,
    )
)
def test_a_manifest_never_deletes_outside_its_folder(tmp_path_factory, entries):
    """Hypothesis: any manifest entries (``..``, absolute, odd parts); files outside stay."""
    base = tmp_path_factory.mktemp("m")
    out = base / "rep"
    _write(out)
    victims = [base / "victim.txt", base / "abs" / "victim.txt", base / "x.png"]
    for v in victims:
        v.parent.mkdir(exist_ok=True)
        v.write_text("keep")
    absolute = [str(base / "abs" / "victim.txt") if e == "/abs/victim.txt" else e for e in entries]
    listed = json.loads((out / MARKER).read_text())
    listed["files"] += absolute
    (out / MARKER).write_text(json.dumps(listed))
    _write(out, "b")
    for v in victims:
        assert v.read_text() == "keep"
    assert "b" in (out / "report.md").read_text()


def test_a_manifest_that_reaches_through_a_link_deletes_nothing_outside(tmp_path):
    out = tmp_path / "rep"
    _write(out)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "data.csv").write_text("keep")
    (out / "link").symlink_to(outside)
    listed = json.loads((out / MARKER).read_text())
    listed["files"] += ["link/data.csv", "../victim.txt", str(tmp_path / "victim.txt")]
    (out / MARKER).write_text(json.dumps(listed))
    (tmp_path / "victim.txt").write_text("keep")
    _write(out, "b")
    assert (outside / "data.csv").read_text() == "keep"
    assert (tmp_path / "victim.txt").read_text() == "keep"


@pytest.mark.parametrize(
    "rel, inside",
    [("a.txt", True), ("figures/a.png", True), ("../a", False), ("/etc/passwd", False),
     ("a/../../b", False), ("", False), ("./a", False), ("a//b", False), ("a\x00b", False)],
)  # fmt: skip
def test_member_path_keeps_only_plain_relative_names(tmp_path, rel, inside):
    assert (member_path(tmp_path, rel) is not None) is inside


# ------------------------------------------------------------------------- --out link
def test_a_report_folder_that_is_a_symlink_is_refused_and_left_alone(tmp_path):
    real = tmp_path / "real"
    _write(real)
    before = sorted(p.name for p in real.rglob("*"))
    link = tmp_path / "link"
    link.symlink_to(real)
    with pytest.raises(ValueError, match="symbolic link"):
        check_out_dir(link)
    with pytest.raises(ValueError, match="symbolic link"):
        _write(link, "b")
    assert link.is_symlink() and sorted(p.name for p in real.rglob("*")) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]  # no stray folder
    rc, _, err, _ = run_cli("paper", "--out", link, "--no-progress")
    assert_clean_error(rc, err, link, "symbolic link")


# ------------------------------------------------------------------------- the journal
def _journal(path):
    return LogJournal(journal_path(path), 2, {})


def test_a_symlink_at_the_journal_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep")
    journal_path(tmp_path / "c.csv").symlink_to(target)
    with pytest.raises(ValueError, match="symbolic link"):
        _journal(tmp_path / "c.csv")
    assert target.read_text() == "keep"
    dangling = tmp_path / "d.csv"
    journal_path(dangling).symlink_to(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="symbolic link"):
        _journal(dangling)
    assert not (tmp_path / "nowhere").exists()


def test_a_fifo_at_the_journal_is_refused_at_once(tmp_path):
    os.mkfifo(journal_path(tmp_path / "c.csv"))
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="FIFO"):
        _journal(tmp_path / "c.csv")
    assert time.monotonic() - t0 < 2


def test_a_second_run_on_a_live_journal_is_refused_and_the_journal_kept(tmp_path):
    first = _journal(tmp_path / "c.csv")
    first.start(np.zeros((2, 2)))
    first.append(0, 0.0, (0.0, 0.0, 0.0, 0.0), np.zeros(2), np.zeros(2))
    with pytest.raises(JournalBusy, match=f"another run \\(pid {os.getpid()}\\)"):
        _journal(tmp_path / "c.csv")
    assert read_log(journal_path(tmp_path / "c.csv")).n_steps == 1  # still the live one
    first.close(remove=True)
    assert not journal_path(tmp_path / "c.csv").exists()


def test_closing_removes_only_its_own_journal(tmp_path):
    first = _journal(tmp_path / "c.csv")
    os.unlink(first.path)
    other = _journal(tmp_path / "c.csv")  # another run's journal at the same path now
    first.close(remove=True)
    assert other.path.exists()
    other.close(remove=True)
    assert not other.path.exists()


_HOLDER = textwrap.dedent(
    """
    import sys, time, numpy as np
    from vqtam.robot.files.journal import LogJournal, journal_path
    j = LogJournal(journal_path(sys.argv[1]), 2, {})
    j.start(np.zeros((2, 2)))
    print("ready", flush=True)
    time.sleep(float(sys.argv[2]))
    """
)


def _holder(path, seconds):
    proc = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(path), str(seconds)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "ready"
    return proc


def test_a_dead_runs_journal_is_replaced_and_a_live_ones_kept(tmp_path):
    log = tmp_path / "c.csv"
    proc = _holder(log, 30)
    try:
        with pytest.raises(JournalBusy, match=f"pid {proc.pid}"):
            _journal(log)
        assert journal_path(log).exists()
    finally:
        proc.kill()
        proc.wait(timeout=10)
    j = _journal(log)  # the lock died with the process: the stale journal is replaced
    j.close(remove=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.kernels
def test_a_second_reproduce_on_the_same_log_says_so_in_one_line(tmp_path):
    pytest.importorskip("roboticstoolbox")  # runs the simulated PUMA: the robot extra
    from vqtam.cli import main

    traj, model = tmp_path / "eight.csv", tmp_path / "m.npz"
    assert main(["teach", "--eight", "vertical_gerono", "-o", str(traj)]) == 0
    assert main(["fit", str(traj), "--cyclic", "-o", str(model)]) == 0
    log = tmp_path / "c.csv"
    proc = _holder(log, 30)
    try:
        rc, _, err, _ = run_cli("reproduce", model, "-o", log, "--steps", "3")
        line = assert_clean_error(rc, err, "another run", str(proc.pid))
        assert journal_path(log).exists() and not log.exists(), line
    finally:
        proc.kill()
        proc.wait(timeout=10)
    rc, out, err, _ = run_cli("reproduce", model, "-o", log, "--steps", "3")
    assert rc == 0, err
    assert read_log(log).n_steps == 3 and not journal_path(log).exists()


# ------------------------------------------------------------------------- plot outputs
@pytest.mark.parametrize("flag", ["--states", "--gif"])
def test_plot_refuses_an_output_that_is_the_default_one(tmp_path, flag):
    log = tmp_path / "run.csv"
    write_log(_log(nj=6), log)
    png = tmp_path / "run.png"
    rc, _, err, _ = run_cli("plot", log, flag, png)
    assert_clean_error(rc, err, flag, "default")
    assert not png.exists()
    rc, _, err, _ = run_cli(
        "plot", log, flag, tmp_path / ("s.png" if flag == "--states" else "s.gif")
    )
    assert rc == 0, err
