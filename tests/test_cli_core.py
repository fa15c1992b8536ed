import json
import os

import numpy as np
import pytest

from vqtam.cli import main
from vqtam.io import read_trajectory, write_trajectory

pytestmark = pytest.mark.kernels


def test_fit_rollout_info(tmp_path, eight, capsys):
    traj = write_trajectory(tmp_path / "eight.csv", eight)
    model = tmp_path / "m.npz"
    assert main(["fit", str(traj), "--memory", "2", "--cyclic", "-o", str(model)]) == 0
    out = tmp_path / "out.csv"
    assert main(["rollout", str(model), "--steps", "8", "-o", str(out)]) == 0
    path, cols = read_trajectory(out)
    assert path.shape == (8, 6)
    assert np.rad2deg(np.sqrt(np.mean((path - eight[1:]) ** 2))) < 0.5
    capsys.readouterr()
    assert main(["info", str(model)]) == 0
    info = json.loads(capsys.readouterr().out)
    # the library's default, TrajectoryModel(): 3 neurons per state of the 8-state eight
    assert info["memory"] == 2 and info["n_neurons"] == 24 and info["d_in"] == 12
    assert info["preset"] == "data"


def test_rollout_from_an_initial_file_with_noise(tmp_path, eight):
    traj = write_trajectory(tmp_path / "eight.npy", eight)
    model = tmp_path / "m.npz"
    main(["fit", str(traj), "--cyclic", "--n-iter", "2000", "-o", str(model)])
    init = write_trajectory(tmp_path / "init.csv", eight[:2])
    out = tmp_path / "o.npz"
    code = main(
        [
            "rollout",
            str(model),
            "--initial",
            str(init),
            "--steps",
            "5",
            "--include-initial",
            "--noise-std-deg",
            "0.1",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    assert read_trajectory(out)[0].shape == (7, 6)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fit", "{d}/missing.csv", "-o", "{d}/m.npz"], "does not exist"),
        (["fit", "{d}/bad.csv", "-o", "{d}/m.npz"], "is not a number"),
        (
            ["fit", "{d}/eight.csv", "--memory", "9", "--cyclic", "-o", "{d}/m.npz"],
            "memory must be smaller",
        ),
        (
            ["fit", "{d}/eight.csv", "--neighborhood", "cone", "-o", "{d}/m.npz"],
            "neighborhood must be one of",
        ),
        (["rollout", "{d}/bad.csv", "-o", "{d}/o.csv"], "not a readable vqtam model"),
        (["rollout", "{d}/m.npz", "--start", "3", "-o", "{d}/o.csv"], "--start must be < 1"),
        (
            ["rollout", "{d}/m.npz", "--initial", "{d}/one.csv", "-o", "{d}/o.csv"],
            "needs the last 2 states",
        ),
        (["info", "{d}/missing.npz"], "does not exist"),
    ],
)
def test_user_errors_exit_2_with_one_line(tmp_path, eight, capsys, argv, message):
    write_trajectory(tmp_path / "eight.csv", eight)
    write_trajectory(tmp_path / "one.csv", eight[:1])
    (tmp_path / "bad.csv").write_text("a,b\n1,x\n")
    main(
        [
            "fit",
            str(tmp_path / "eight.csv"),
            "--cyclic",
            "--n-iter",
            "200",
            "-o",
            str(tmp_path / "m.npz"),
        ]
    )
    code = main([a.format(d=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err


def test_argument_types_are_checked(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fit", "x.csv", "--memory", "0", "-o", "m.npz"])
    assert exc.value.code == 2
    assert "expected a whole number >= 1" in capsys.readouterr().err


def test_info_shows_every_fitted_setting(tmp_path, eight, capsys):
    traj = write_trajectory(tmp_path / "eight.csv", eight)
    model = tmp_path / "m.npz"
    argv = ["fit", str(traj), "--cyclic", "--memory", "3", "--lag", "2", "-o", str(model)]
    assert main([*argv, "--readout", "llm", "--n-neurons", "12"]) == 0
    capsys.readouterr()
    assert main(["info", str(model)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["preset"] == "data" and info["memory"] == 3
    assert (info["lag"], info["lag_fitted"], info["n_history"]) == (2, 2, 5)
    assert info["output"] == "llm" and info["params"]["output"] == "llm"
    assert (info["n_neurons"], info["d_in"], info["d_out"], info["n_dims"]) == (12, 18, 6, 6)
    assert info["cyclic"] is True and info["context"] is None and info["training_states"] == [8]
    assert info["map_size"] == "fits its data"  # a local-linear readout is not judged


@pytest.mark.skipif(
    os.environ.get("NUMBA_DISABLE_JIT") == "1",
    reason="a 1000-neuron map on 500 states: hours as plain Python; the small fits cover the kernels",
)
def test_the_papers_map_on_500_states_warns_on_stderr_in_one_line(tmp_path, capsys):
    from vqtam import crossing_curve

    traj = write_trajectory(tmp_path / "q.npy", crossing_curve("gerono", 500))
    paper, data = tmp_path / "paper.npz", tmp_path / "data.npz"
    assert main(["fit", str(traj), "--cyclic", "--preset", "paper", "-o", str(paper)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("warning: the map is too small")
    assert "50 neurons for 500 training states" in err
    # the fix in the command's own options, not the library's parameters
    assert "--n-neurons 1500 --n-iter 150000" in err and "without --preset paper" in err
    assert "TrajectoryModel()" not in err
    assert main(["rollout", str(paper), "-o", str(tmp_path / "p.npy")]) == 0
    done = capsys.readouterr()
    assert done.out.startswith("wrote 500 states") and "warning: the map is too small" in done.err
    path = np.load(tmp_path / "p.npy")
    assert len(np.unique(path.round(9), axis=0)) < 50  # what the warning warns of
    # the default is the data-sized map: no warning, every state reproduced
    assert main(["fit", str(traj), "--cyclic", "-o", str(data)]) == 0
    assert capsys.readouterr().err == ""
    assert main(["rollout", str(data), "-o", str(tmp_path / "d.npy")]) == 0
    assert capsys.readouterr().err == ""
    assert len(np.unique(np.load(tmp_path / "d.npy").round(9), axis=0)) == 500


@pytest.mark.parametrize("header", [True, False])
def test_a_csv_is_read_whole_with_or_without_a_header(tmp_path, header, capsys):
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from hypothesis.extra.numpy import arrays

    from vqtam.io import csv_has_header

    @settings(max_examples=25, deadline=None)
    @given(
        arrays(
            np.float64,
            st.tuples(st.integers(1, 12), st.integers(1, 4)),
            elements=st.floats(-1e3, 1e3, allow_nan=False),
        )
    )
    def check(states):
        path = tmp_path / "t.csv"
        lines = [",".join(repr(float(v)) for v in row) for row in states]
        if header:
            lines.insert(0, ",".join(f"q{i}_rad" for i in range(states.shape[1])))
        path.write_text("# a comment\n" + "\n".join(lines) + "\n", encoding="utf-8")
        got, columns = read_trajectory(path)
        np.testing.assert_array_equal(got, states)  # every row, the first one too
        assert csv_has_header(path) is header
        assert columns[0] == ("q0_rad" if header else "dim0")

    check()
    # the CLI says when it read a file without a header
    traj = tmp_path / "eight.csv"
    rows = [",".join(str(v) for v in r) for r in np.random.default_rng(0).normal(size=(9, 2))]
    traj.write_text(("a,b\n" if header else "") + "\n".join(rows) + "\n", encoding="utf-8")
    assert main(["fit", str(traj), "-o", str(tmp_path / "m.npz")]) == 0
    err = capsys.readouterr().err
    if header:
        assert "no header" not in err
    else:
        assert f"note: {traj} has no header row: read all 9 rows as states" in err


@pytest.mark.parametrize("verb", ["rollout", "reproduce"])
def test_help_names_the_history_length_a_start_needs(verb, capsys):
    with pytest.raises(SystemExit):
        main([verb, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "MEMORY rows" not in text
    assert "(memory - 1) * lag + 1 states" in text and "n_history" in text


def test_an_initial_file_too_short_for_a_lag_spaced_model_says_how_many_rows(tmp_path, capsys):
    from vqtam import crossing_curve

    traj = write_trajectory(tmp_path / "q.npy", crossing_curve("gerono", 80))
    model = tmp_path / "m.npz"
    assert (
        main(["fit", str(traj), "--cyclic", "--memory", "3", "--lag", "8", "-o", str(model)]) == 0
    )
    init = write_trajectory(tmp_path / "init.csv", crossing_curve("gerono", 80)[:3])
    capsys.readouterr()
    assert (
        main(["rollout", str(model), "--initial", str(init), "-o", str(tmp_path / "o.csv")]) == 2
    )
    assert "the model needs the last 17 states" in capsys.readouterr().err
