"""``vqtam paper``: an end-to-end run on tiny settings, bad input as one line, interruption."""

import pytest

import vqtam.study.report.write as study_report
from vqtam.cli import main
from vqtam.study import StudySettings, sweep


def _run(capsys, *argv):
    code = main(["paper", *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def tiny_quick(monkeypatch):
    """Make --quick mean the tiny settings, so that a CLI run takes a few seconds."""
    monkeypatch.setattr(StudySettings, "quick", classmethod(lambda cls, n=None: cls.tiny()))


def test_a_run_writes_the_report_and_prints_the_verdicts(tmp_path, capsys, tiny_quick):
    out = tmp_path / "rep"
    code, stdout, stderr = _run(capsys, "--quick", "--out", out, "--jobs", 1, "--no-progress")
    assert code == 0, stderr
    assert (out / "report.html").exists() and (out / "report.md").exists()
    assert (out / "figures" / "e3_noise.png").exists() and (out / "numbers.json").exists()
    for cid in ("C1", "C2", "C3", "C4", "C5", "C6a", "C6b", "C7"):
        assert f"\n{cid}" in "\n" + stdout
    assert "total" in stdout and str(out / "report.html") in stdout
    page = (out / "report.html").read_text()
    assert f"vqtam paper --out {out} --quick" in page


def _one_line_error(code, stderr, text):
    assert code == 2
    assert stderr.count("\n") == 1 and text in stderr and "Traceback" not in stderr


def test_seeds_below_one(capsys):
    code, _, err = _run(capsys, "--seeds", 0)
    _one_line_error(code, err, "--seeds must be a whole number >= 1, got 0")


def test_jobs_below_one(capsys):
    code, _, err = _run(capsys, "--jobs", 0)
    _one_line_error(code, err, "--jobs must be a whole number >= 1, got 0")


def test_an_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = _run(capsys, "--out", blocker / "report")
    _one_line_error(code, err, "--out")
    assert "cannot write" in err


def test_a_foreign_out_folder_is_never_replaced(tmp_path, capsys):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("keep me")
    code, _, err = _run(capsys, "--out", tmp_path / "mine")
    _one_line_error(code, err, "refusing to replace it")
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "keep me"


def test_an_unreachable_dask_scheduler(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT_S", 0.5)
    code, _, err = _run(capsys, "--out", tmp_path / "r", "--dask-scheduler", "tcp://127.0.0.1:9")
    _one_line_error(code, err, "--dask-scheduler: cannot reach the Dask scheduler")
    assert not (tmp_path / "r").exists()


def test_an_interrupted_run_leaves_no_half_written_report(
    tmp_path, capsys, tiny_quick, monkeypatch
):
    out = tmp_path / "rep"
    assert _run(capsys, "--quick", "--out", out, "--jobs", 1, "--no-progress")[0] == 0
    before = (out / "report.html").read_bytes()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(study_report, "build_figures", interrupted)
    code, _, err = _run(capsys, "--quick", "--out", out, "--jobs", 1, "--no-progress")
    assert code == 130 and "interrupted" in err
    assert (out / "report.html").read_bytes() == before  # the previous report is intact
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]  # nothing half-written beside it


def test_help_prints_percent_once(capsys):
    with pytest.raises(SystemExit):
        main(["paper", "--help"])
    text = capsys.readouterr().out
    assert "95 % confidence" in text and "%%" not in text


def test_start_up_is_timed_from_the_command_not_the_process():
    """./run execs the command after its environment check: that time is not start-up."""
    import subprocess
    import sys

    code = (
        "import time, vqtam.cli.study as s; "
        "print(time.perf_counter() - (s._T_IMPORT - s._CPU_AT_IMPORT))"
    )
    # bash waits 10 s (an environment check), then execs Python in the same process
    out = subprocess.run(
        ["bash", "-c", f'sleep 10; exec "{sys.executable}" -c "{code}"'],
        capture_output=True,
        text=True,
        check=True,
    )
    assert 0.0 < float(out.stdout) < 10.0
