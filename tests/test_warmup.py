"""``vqtam warmup``: the public warm-up verb, its steps and its progress output."""

import sys

import pytest

import vqtam.warmup as warmup
from vqtam.cli import main


def _fake_steps(calls):
    return (
        ("first", None, lambda: calls.append("first")),
        ("robot step", "robot", lambda: calls.append("robot")),
        ("never", "nosuchextra", lambda: calls.append("never")),
    )


def test_steps_follow_the_installed_extras(monkeypatch):
    calls = []
    monkeypatch.setattr(warmup, "STEPS", _fake_steps(calls))
    monkeypatch.setattr(warmup, "packages", lambda extra: [(f"{extra}_pkg", extra)])
    monkeypatch.setattr(warmup, "_installed", lambda module: module == "robot_pkg")
    names = [s[0] for s in warmup.steps_for_installed()]
    assert names == ["first", "robot step"]


def test_plain_lines_without_tqdm(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(warmup, "STEPS", _fake_steps(calls)[:1])
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # import fails: no tqdm
    warmup.warm_up(progress=True)
    err = capsys.readouterr().err
    assert calls == ["first"]
    assert "vqtam warmup: [1/1] core: first" in err


def test_no_progress_is_silent(monkeypatch, capsys):
    monkeypatch.setattr(warmup, "STEPS", _fake_steps([])[:1])
    warmup.warm_up(progress=False)
    assert capsys.readouterr().err == ""


@pytest.mark.kernels
def test_cli_verb_compiles_every_installed_step(capsys):
    assert main(["warmup", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("vqtam: kernels ready for core")


def test_the_dynamic_plants_move_is_a_warmup_step():
    from numba.core import config

    from vqtam.robot.plants import move_kernel

    steps = {what: (extra, fn) for what, extra, fn in warmup.STEPS}
    assert steps["dynamic plant"][0] == "robot"
    pytest.importorskip("roboticstoolbox")
    steps["dynamic plant"][1]()
    if not config.DISABLE_JIT:  # compiled for the one signature the plant calls it with
        assert len(move_kernel._move.signatures) == 1


def test_private_entry_point_still_works(monkeypatch):
    import vqtam._warmup as private

    seen = []
    monkeypatch.setattr("vqtam.cli.main", lambda argv: seen.append(argv) or 0)
    assert private.main() == 0
    assert seen == [["warmup"]]
