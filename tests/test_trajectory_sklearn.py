"""TrajectoryModel by scikit-learn's own test, in a Pipeline, and pickled as it is saved."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

from vqtam import TrajectoryModel, crossing_curve
from vqtam.rollout import rollout_pipeline

pytestmark = pytest.mark.kernels


@parametrize_with_checks([TrajectoryModel(random_state=0)])
def test_scikit_learn_conventions(estimator, check):
    # No expected failures: every check applies (docs/core.md, "scikit-learn's checks").
    # X is a trajectory (n_states, n_dims); y is ignored (target_tags.required is False).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # MapSizeWarning on random X
        check(estimator)


def test_y_is_scikit_learns_and_cyclic_is_a_keyword():
    q = crossing_curve("gerono", 16, n_dims=2)
    a = TrajectoryModel(random_state=0).fit(q, cyclic=True)
    b = TrajectoryModel(random_state=0).fit(q, np.zeros(len(q)), cyclic=True)  # y ignored
    assert np.array_equal(a.estimator_.weights_in_, b.estimator_.weights_in_)
    assert a.n_features_in_ == 2 and a.cyclic_
    with pytest.raises(TypeError, match=r"pass cyclic=True by keyword"):
        TrajectoryModel().fit(q, True)


def test_a_one_dimensional_x_is_refused_as_scikit_learn_refuses_it():
    with pytest.raises(ValueError, match="Reshape your data"):
        TrajectoryModel().fit(np.sin(np.linspace(0, 6, 30)))
    # a list of 1-D arrays is not read as the rows of one trajectory
    with pytest.raises(ValueError, match=r"X\[0\] must be a 2-D array.*Reshape your data"):
        TrajectoryModel().fit([np.sin(np.linspace(0, 6, 30)), np.cos(np.linspace(0, 6, 30))])
    # nested lists of numbers are one trajectory, as for any scikit-learn estimator
    m = TrajectoryModel(random_state=0).fit([[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]])
    assert m.n_dims_ == 2 and len(m.training_sequences_) == 1
    # a scalar signal is one column
    m = TrajectoryModel(random_state=0).fit(np.sin(np.linspace(0, 6, 30))[:, None])
    assert m.n_dims_ == 1


def test_two_d_predict_holds_each_state_as_a_history():
    q = crossing_curve("gerono", 16, n_dims=2)
    m = TrajectoryModel(memory=2, random_state=0).fit(q, cyclic=True)
    held = np.repeat(q[:, None, :], m.n_history_, axis=1)
    assert np.array_equal(m.predict(q), m.predict(held))
    assert np.array_equal(m.predict(q[3:4])[0], m.predict_next(held[3]))
    with pytest.raises(ValueError, match="X has 3 features, but TrajectoryModel is expecting 2"):
        m.predict(np.zeros((4, 3)))


def stretched_eight(n=40, seed=0):
    """An eight whose two dimensions differ by a factor 1000 in scale and are off-centre.

    Seeded: an unseeded curve made this test's verdict a matter of chance (CI's no-JIT pass
    drew one of the eights on which a 2-neuron-per-state map merged the crossing's branches).
    """
    q = crossing_curve("gerono", n, n_dims=2, random_state=seed)
    return q * np.array([1000.0, 1.0]) + np.array([5000.0, -3.0])


def lap_error(pipe, q):
    """Largest deviation of a pipeline's lap from the training eight, per dimension's range."""
    model = pipe[-1]
    distinct = q[:-1]  # the eight is closed: its last state repeats the first
    path = rollout_pipeline(pipe, distinct[: model.n_history_], len(distinct))
    successors = np.roll(distinct, -model.n_history_, axis=0)
    assert path.shape == distinct.shape
    return float(np.max(np.abs(path - successors) / np.ptp(q, axis=0)))


def test_a_pipeline_with_a_scaler_fits_and_rolls_out_in_the_data_units():
    q = stretched_eight()
    pipe = Pipeline([("s", StandardScaler()), ("m", TrajectoryModel(random_state=0))])
    pipe.fit(q, m__cyclic=True)  # the old failure: "cyclic must be True or False, got None"
    model = pipe[-1]
    assert model.n_dims_ == 2 and model.cyclic_
    distinct = q[:-1]
    assert np.allclose(q[-1], q[0])
    start = distinct[: model.n_history_]
    path = rollout_pipeline(pipe, start, len(distinct))
    # in the data's units: back on the training eight, every state
    assert lap_error(pipe, q) < 1e-2
    # the model's own rollout is in the scaler's units, not the data's
    scaled = model.rollout(pipe[0].transform(start), len(distinct))
    assert np.allclose(pipe[0].inverse_transform(scaled), path)
    assert np.abs(scaled).max() < 3.0 < np.abs(path).max()
    # pipeline predict and score go through the scaler too (scikit-learn's reading)
    assert pipe.predict(q).shape == q.shape
    assert pipe.score(q) > -0.05


@pytest.mark.skipif(
    __import__("numba").config.DISABLE_JIT, reason="40 fits: the kernels' Python run is above"
)
def test_a_pipeline_reproduces_generated_stretched_eights():
    # Generated cases, not one eight: standardising a 1000:1 eight changes its crossing's angle,
    # and with 2 neurons per state 5 of these 40 eights lost a state at the crossing (two
    # branches on one neuron). The data-sized map (3 per state) goes round each of them.
    errors = {}
    for seed in range(40):
        q = stretched_eight(seed=seed)
        pipe = Pipeline([("s", StandardScaler()), ("m", TrajectoryModel(random_state=0))])
        errors[seed] = lap_error(pipe.fit(q, m__cyclic=True), q)
    assert max(errors.values()) < 1e-2, {k: round(v, 3) for k, v in errors.items() if v >= 1e-2}


def test_a_pipeline_fits_without_any_fit_parameter():
    q = stretched_eight()
    pipe = Pipeline([("s", StandardScaler()), ("m", TrajectoryModel(random_state=0))]).fit(q)
    assert pipe[-1].cyclic_ is False and pipe[-1].n_features_in_ == 2


@pytest.mark.parametrize("kind", ["one", "context"])
def test_a_pickle_holds_what_the_npz_holds(tmp_path, kind):
    q = crossing_curve("gerono", 60)
    if kind == "one":
        model = TrajectoryModel(random_state=0).fit(q, cyclic=True)
        predict = model.predict
    else:
        model = TrajectoryModel(context="label", random_state=0).fit([q, q[::-1]], cyclic=True)
        predict = model.select(1).predict
    model.save(tmp_path / "m.npz")
    blob = pickle.dumps(model)
    npz = (tmp_path / "m.npz").stat().st_size
    # the old pickle held the derived arrays: 8.1 MB against an 86 kB file for 500 states
    assert len(blob) < 1.5 * npz + 20_000, (len(blob), npz)
    back = pickle.loads(blob)
    histories = np.stack([q[i : i + model.n_history_] for i in range(20)])
    assert np.array_equal(
        predict(histories), (back.select(1) if kind != "one" else back).predict(histories)
    )
    start = model.start_histories_[0]
    label = None if kind == "one" else 0
    assert np.array_equal(
        model.rollout(start, 50, label=label), back.rollout(start, 50, label=label)
    )
    assert back.get_params() == model.get_params()
    assert set(vars(back)) == set(vars(model))


def test_an_unfitted_model_pickles_as_any_estimator():
    m = TrajectoryModel(memory=3, lag=2)
    back = pickle.loads(pickle.dumps(m))
    assert back.get_params() == m.get_params() and not hasattr(back, "estimator_")
