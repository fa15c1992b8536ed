"""`vqtam fit`'s model options: presets, the delay-tap spacing, the readouts."""

import numpy as np
import pytest

import vqtam
from vqtam.cli import main
from vqtam.io import write_trajectory


def _dense_eight(n_states: int = 41) -> np.ndarray:
    """A two-joint figure-eight of n_states distinct states, closed, radians."""
    t = np.linspace(0.0, 2.0 * np.pi, n_states + 1)
    return np.column_stack([0.6 * np.sin(t), 0.4 * np.sin(2.0 * t)])


def _fit(tmp_path, traj: np.ndarray, *options: str):
    src = write_trajectory(tmp_path / "traj.csv", traj)
    out = tmp_path / "m.npz"
    assert main(["fit", str(src), "--cyclic", "-o", str(out), *options]) == 0
    return vqtam.load(out)


def test_no_option_gives_the_librarys_default_model_bit_for_bit(tmp_path, eight):
    # One set of defaults: `vqtam fit` without options is TrajectoryModel() (seed 0).
    cli = _fit(tmp_path, eight)
    lib = vqtam.TrajectoryModel(random_state=0).fit(eight, cyclic=True)
    assert cli.preset == "data"
    assert {k: cli.vqtam_params_[k] for k in lib.vqtam_params_} == lib.vqtam_params_
    assert cli.lag_ == lib.lag_
    np.testing.assert_array_equal(cli.estimator_.weights_in_, lib.estimator_.weights_in_)
    np.testing.assert_array_equal(cli.estimator_.weights_out_, lib.estimator_.weights_out_)


def test_preset_paper_gives_the_papers_model_bit_for_bit(tmp_path, eight):
    cli = _fit(tmp_path, eight, "--preset", "paper", "--n-iter", "400")
    lib = vqtam.TrajectoryModel.paper(memory=2, n_iter=400, random_state=0)
    lib.fit(eight, cyclic=True)
    assert cli.preset == "paper"
    assert {k: cli.vqtam_params_[k] for k in lib.vqtam_params_} == lib.vqtam_params_
    assert cli.lag_ == 1
    np.testing.assert_array_equal(cli.estimator_.weights_in_, lib.estimator_.weights_in_)
    np.testing.assert_array_equal(cli.estimator_.weights_out_, lib.estimator_.weights_out_)


def test_preset_data_sizes_the_map_from_the_data_and_fits_a_dense_eight(tmp_path):
    eight = _dense_eight(41)
    data = _fit(tmp_path, eight, "--preset", "data")
    assert data.vqtam_params_["n_neurons"] == 123  # 3 per training pair
    assert data.vqtam_params_["sigma0"] == 5.0
    paper = _fit(tmp_path, eight, "--preset", "paper")
    assert paper.vqtam_params_["n_neurons"] == 50
    cycle = eight[:-1]

    def one_step_deg(model):
        h = model.n_history_
        errs = [
            np.linalg.norm(
                model.predict_next(np.roll(cycle, -k, axis=0)[:h]) - cycle[(k + h) % len(cycle)]
            )
            for k in range(len(cycle))
        ]
        return np.rad2deg(max(errs))

    assert one_step_deg(data) < 0.1  # a 41-state eight: the data preset learns every step
    assert one_step_deg(paper) > 1.0  # the paper's 50 neurons and sigma0 25 do not


def test_an_option_given_overrides_the_preset(tmp_path):
    m = _fit(tmp_path, _dense_eight(41), "--preset", "data", "--n-neurons", "30")
    assert m.vqtam_params_["n_neurons"] == 30
    assert m.vqtam_params_["sigma0"] == 5.0  # still the preset's
    m = _fit(tmp_path, _dense_eight(20), "--preset", "paper", "--sigma0", "3", "--n-iter", "300")
    assert (m.vqtam_params_["sigma0"], m.vqtam_params_["n_neurons"]) == (3.0, 50)


def test_lag_spaces_the_delay_taps(tmp_path):
    m = _fit(tmp_path, _dense_eight(41), "--memory", "3", "--lag", "4", "--n-iter", "300")
    assert (m.lag_, m.n_history_) == (4, 9)  # (memory - 1) lag + 1 states


@pytest.mark.parametrize("readout", ["llm", "ksom"])
def test_readout_selects_the_local_output(tmp_path, readout):
    m = _fit(tmp_path, _dense_eight(41), "--preset", "data", "--readout", readout)
    assert m.estimator_.output == readout
    assert m.vqtam_params_["output"] == readout


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--preset", "tuned"], "argument --preset: invalid choice: 'tuned'"),
        (["--readout", "cone"], "argument --readout: invalid choice: 'cone'"),
        (["--projection", "flat"], "argument --projection: invalid choice: 'flat'"),
        (["--lag", "0"], "argument --lag: expected a whole number >= 1"),
        (["--n-neurons", "-3"], "argument --n-neurons: expected a whole number >= 1"),
    ],
)
def test_bad_model_options_exit_2_naming_the_option(tmp_path, eight, capsys, options, message):
    src = write_trajectory(tmp_path / "traj.csv", eight)
    with pytest.raises(SystemExit) as exc:
        main(["fit", str(src), "-o", str(tmp_path / "m.npz"), *options])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "m.npz").exists()


def test_a_lag_too_long_for_the_trajectory_is_one_clear_line(tmp_path, eight, capsys):
    src = write_trajectory(tmp_path / "traj.csv", eight)
    code = main(["fit", str(src), "--cyclic", "--lag", "7", "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err
    assert code == 2
    assert "lag" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
