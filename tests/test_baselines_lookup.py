"""vqtam.baselines.lookup: the predictive look-up table (and the shared delay-line interface)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.exceptions import NotFittedError

import vqtam
from conftest import joint_space_eight
from vqtam.baselines import LookupTable
from vqtam.memory import GOAL_WINDOWS


def _deg_nrmse(desired, retrieved):
    return float(np.rad2deg(vqtam.nrmse(desired, retrieved)))


def _brute_force(windows, successors, x):
    """Plain reference: scan the stored windows, keep the first strictly nearer one."""
    best, best_d = 0, np.inf
    for j, w in enumerate(windows):
        d = sum((a - b) ** 2 for a, b in zip(w, x, strict=True))
        if d < best_d:
            best, best_d = j, d
    return successors[best]


# ---------------------------------------------------------------------------- behaviour
def test_memory_two_reproduces_the_eight(eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    path = table.rollout(table.start_histories_[0], n_steps=8)
    assert _deg_nrmse(eight[1:], path) < 0.5
    # Twice round: the crossing (states 0, 4, 8) is left for the right lobe every time.
    twice = table.rollout(table.start_histories_[0], n_steps=16)
    np.testing.assert_array_equal(twice, np.vstack([eight[1:], eight[1:]]))


def test_memory_one_fails_at_the_crossing(eight):
    table = LookupTable(memory=1).fit(eight, cyclic=True)
    path = table.rollout(table.start_histories_[0], n_steps=8)
    assert _deg_nrmse(eight[1:], path) > 5.0
    # The crossing recalls its first stored successor only: one lobe, states 1-4 twice.
    np.testing.assert_array_equal(path, np.vstack([eight[1:5], eight[1:5]]))
    visited = {tuple(np.round(s, 12)) for s in path}
    distinct = {tuple(np.round(s, 12)) for s in eight[:-1]}
    assert len(visited) <= len(distinct) // 2 + 1


def test_open_trajectory_continues_from_its_start():
    rng = np.random.default_rng(3)
    traj = np.cumsum(rng.normal(size=(12, 3)), axis=0)
    table = LookupTable(memory=3).fit(traj)
    np.testing.assert_array_equal(table.start_histories_[0], traj[:3])
    path = table.rollout(table.start_histories_[0], n_steps=9)
    np.testing.assert_array_equal(path, traj[3:])


def test_several_trajectories_each_from_its_start():
    a = joint_space_eight(amplitude_deg=20.0)
    b = joint_space_eight(amplitude_deg=40.0) + 0.3
    table = LookupTable(memory=2).fit([a, b], cyclic=True)
    assert len(table.start_histories_) == 2
    for traj, start in zip((a, b), table.start_histories_, strict=True):
        path = table.rollout(start, n_steps=8)
        assert _deg_nrmse(traj[1:], path) < 1e-9


def test_training_windows_are_delay_embed_pairs(eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    x_in, x_out = vqtam.delay_embed(eight, 2, cyclic=True)
    np.testing.assert_array_equal(table.windows_, x_in)
    np.testing.assert_array_equal(table.successors_, x_out)
    assert table.training_sequences_[0].shape == (8, 6)
    assert table.cyclic_ is True
    assert table.n_dims_ == 6


def test_parameter_count():
    assert LookupTable.training_parameters == ()
    assert LookupTable.n_training_parameters == 0


# ---------------------------------------------------------------------------- oracle
def test_predictions_equal_a_brute_force_nearest_neighbour():
    rng = np.random.default_rng(0)
    trajs = [rng.normal(size=(15, 2)), rng.normal(size=(11, 2))]
    table = LookupTable(memory=3).fit(trajs)
    histories = rng.normal(scale=1.5, size=(40, 3, 2))
    got = table.predict(histories)
    for h, g in zip(histories, got, strict=True):
        x = h[::-1].ravel()
        np.testing.assert_array_equal(g, _brute_force(table.windows_, table.successors_, x))
        np.testing.assert_array_equal(table.predict_next(h), g)


def test_ties_go_to_the_first_stored_window():
    # Windows [1] and [-1] are equidistant from [0]; [0] then recalls the first one's successor.
    traj = np.array([[1.0], [5.0], [-1.0], [7.0]])
    table = LookupTable(memory=1).fit(traj)
    assert table.nearest([[0.0]]) == 0
    np.testing.assert_array_equal(table.predict_next([[0.0]]), [5.0])
    # A window stored twice with two successors: the first one is recalled.
    dup = np.array([[0.0], [1.0], [0.0], [2.0]])
    np.testing.assert_array_equal(LookupTable(memory=1).fit(dup).predict_next([0.0]), [1.0])


def test_novelty_is_zero_on_training_windows(eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    assert table.novelty(table.start_histories_[0]) == 0.0
    assert table.novelty(table.start_histories_[0] + 0.01) > 0.0


# ---------------------------------------------------------------------------- noise
def test_noise_rollouts_are_deterministic_for_a_seed(eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    start = table.start_histories_[0]
    a = table.rollout(start, 40, noise_std=0.2, random_state=7)
    b = table.rollout(start, 40, noise_std=0.2, random_state=np.random.default_rng(7))
    c = table.rollout(start, 40, noise_std=0.2, random_state=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(
        table.rollout(start, 8, noise_std=0.0, random_state=1), table.rollout(start, 8)
    )


def test_noise_is_drawn_like_trajectory_model(eight):
    # The same seed must give every model the same noise: check the draw through a model
    # that reveals its input (a table whose successor is the window's newest state + 0).
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    seen = []
    table._predict_vector = lambda x: (seen.append(x.copy()), x[:6])[1]
    table.rollout(table.start_histories_[0], 5, noise_std=0.1, random_state=3)
    noise = np.random.default_rng(3).normal(0.0, 0.1, size=(5, 12))
    np.testing.assert_allclose(seen[0] - noise[0], vqtam.memory.delay_vector(eight[[7, 0]]))


# ---------------------------------------------------------------------------- persistence
def test_save_load_round_trip(tmp_path, eight):
    table = LookupTable(memory=2).fit([eight, eight[::-1] + 0.1], cyclic=True)
    path = tmp_path / "table.npz"
    table.save(path)
    back = vqtam.load(path)
    assert isinstance(back, LookupTable)
    assert back.memory == 2 and back.cyclic_ is True and back.n_dims_ == 6
    hist = np.random.default_rng(1).normal(size=(20, 2, 6))
    np.testing.assert_array_equal(back.predict(hist), table.predict(hist))
    for s0, s1 in zip(table.start_histories_, back.start_histories_, strict=True):
        np.testing.assert_array_equal(s0, s1)
    np.testing.assert_array_equal(
        back.rollout(back.start_histories_[1], 12, noise_std=0.05, random_state=2),
        table.rollout(table.start_histories_[1], 12, noise_std=0.05, random_state=2),
    )


def test_damaged_file_is_reported(tmp_path, eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    meta, arrays = table._get_state()
    arrays["windows"] = arrays["windows"][:, :5]
    with pytest.raises(ValueError, match="inconsistent"):
        LookupTable._from_state(meta, arrays)


# ---------------------------------------------------------------------------- bad input
def test_unfitted_model_says_so():
    table = LookupTable()
    with pytest.raises(NotFittedError, match="not fitted yet"):
        table.predict_next(np.zeros((2, 6)))
    with pytest.raises(NotFittedError, match="not fitted yet"):
        table.rollout(np.zeros((2, 6)), 3)
    with pytest.raises(NotFittedError, match="not fitted yet"):
        table.save("unused.npz")


@pytest.mark.parametrize(
    ("history", "match"),
    [
        (np.zeros((3, 6)), r"history must have shape \(memory, n_dims\) = \(2, 6\)"),
        (np.zeros((2, 5)), r"history must have shape .* got an array of shape \(2, 5\)"),
        (np.zeros(6), r"history must have shape"),
        (np.full((2, 6), np.nan), "history must contain only finite values"),
        ("abc", "history must be an array of numbers"),
    ],
)
def test_bad_history(eight, history, match):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    with pytest.raises((ValueError, TypeError), match=match):
        table.predict_next(history)


def test_bad_rollout_and_predict_arguments(eight):
    table = LookupTable(memory=2).fit(eight, cyclic=True)
    start = table.start_histories_[0]
    with pytest.raises(ValueError, match="initial_history must have shape"):
        table.rollout(start[:1], 3)
    with pytest.raises(ValueError, match="n_steps must be an integer >= 0, got -1"):
        table.rollout(start, -1)
    with pytest.raises(ValueError, match="noise_std must be a finite number in"):
        table.rollout(start, 3, noise_std=-0.1)
    with pytest.raises(TypeError, match="random_state must be None, an int"):
        table.rollout(start, 3, noise_std=0.1, random_state="seed")
    with pytest.raises(ValueError, match=r"histories must have shape \(n, memory, n_dims\)"):
        table.predict(np.zeros((4, 3, 6)))


def test_bad_fit_arguments(eight):
    with pytest.raises(ValueError, match=r"memory must be smaller .* memory=8 .* 8 distinct"):
        LookupTable(memory=8).fit(eight, cyclic=True)
    with pytest.raises(ValueError, match=r"memory must be smaller .* memory=9 .* 9 states"):
        LookupTable(memory=9).fit(eight)
    with pytest.raises(ValueError, match="memory must be an integer >= 1, got 0"):
        LookupTable(memory=0).fit(eight)
    with pytest.raises(TypeError, match="memory must be an integer"):
        LookupTable(memory=1.5).fit(eight)
    with pytest.raises(ValueError, match=r"trajectories must contain only finite values"):
        LookupTable().fit(np.where(np.eye(9, 6) > 0, np.nan, eight))
    with pytest.raises(TypeError, match="cyclic must be True or False"):
        LookupTable().fit(eight, cyclic="yes")
    with pytest.raises(ValueError, match=r"trajectories\[1\] has 5 columns"):
        LookupTable().fit([eight, eight[:, :5]])
    with pytest.raises(TypeError, match="unexpected keyword argument 'n_neurons'"):
        LookupTable(memory=2, n_neurons=5)


# ---------------------------------------------------------------------------- properties
@settings(max_examples=30, deadline=None)
@given(
    n_dims=st.integers(1, 4),
    memory=st.integers(1, 4),
    extra=st.integers(1, 6),
    n_steps=st.integers(0, 12),
    cyclic=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_shapes(n_dims, memory, extra, n_steps, cyclic, seed):
    rng = np.random.default_rng(seed)
    traj = rng.normal(size=(memory + extra, n_dims))
    table = LookupTable(memory=memory).fit(traj, cyclic=cyclic)
    # an open trajectory's goal is held: GOAL_WINDOWS * memory more windows end at it
    n_pairs = len(traj) if cyclic else len(traj) - memory + GOAL_WINDOWS * memory
    assert table.windows_.shape == (n_pairs, memory * n_dims)
    start = table.start_histories_[0]
    assert start.shape == (memory, n_dims)
    assert table.predict_next(start).shape == (n_dims,)
    path = table.rollout(start, n_steps, noise_std=0.1, random_state=seed)
    assert path.shape == (n_steps, n_dims)
    assert table.predict(rng.normal(size=(3, memory, n_dims))).shape == (3, n_dims)
    # Every recalled state is a stored successor.
    succ = {tuple(s) for s in table.successors_}
    assert all(tuple(s) in succ for s in path)
