"""Open trajectories arrive (issue 18, item 5): stalls move on, extrapolation stays in reach.

Behavioural: on generated open strokes learned by maps coarser than their data (fewer neurons
than states, where the winner readout has fixed points away from the goal), every rollout of
the winner output settles on the final state; on LASA the shapes where plain VQTAM stalled
and where VQTAM-LLM diverged arrive. Units: tests on strokes are relative to the stroke's
extent; LASA's are millimetres.
"""

import pickle
import warnings

import numpy as np
import pytest

from test_open_goal import CASES, open_shape, settled
from vqtam import TrajectoryModel
from vqtam._trajectory_arrival import Arrival, _successors
from vqtam.io import load

#: A map coarser than its 90 states: 30 neurons (3 states per neuron).
COARSE = 30


def _coarse_path(output: str, a: np.ndarray, seed: int, after: int = 60):
    q = open_shape(a)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the MapSizeWarning is what this map is for
        model = TrajectoryModel(output=output, n_neurons=COARSE, random_state=seed)
        model.fit(q, cyclic=False)
    return q, model, model.rollout(model.start_histories_[0], len(q) + after)


@pytest.mark.parametrize("case", range(15))
def test_a_coarse_winner_map_moves_on_from_a_stall_and_settles_on_the_goal(case):
    # the old code stalled on every one of these 15 (final error > 100 % of the extent)
    q, _, path = _coarse_path("winner", *CASES[case])
    assert settled(path, q), np.linalg.norm(path[-1] - q[-1]) / np.ptp(q, axis=0).max()


def test_the_stall_rule_only_acts_off_the_goal():
    q, model, path = _coarse_path("winner", *CASES[0])
    arrival = model.arrival_
    goal_neuron = model.winner(np.repeat(q[-1:], model.n_history_, axis=0))
    assert arrival.goal[goal_neuron]
    assert not arrival.goal.all()
    # at rest on the goal the rollout repeats the goal neuron's output: it holds
    held = model.rollout(np.repeat(path[-1:], model.n_history_, axis=0), 10)
    np.testing.assert_array_equal(held, np.repeat(path[-1:], 10, axis=0))


@pytest.mark.parametrize("case", range(15))
def test_a_coarse_map_ends_exactly_on_the_recorded_goal(case):
    # a goal neuron's prototype is smoothed by the neighbourhood: before, the rollout held
    # still on it, off the final state; now it emits the final state it stands for
    q, model, path = _coarse_path("winner", *CASES[case])
    goal_neuron = model.winner(np.repeat(q[-1:], model.n_history_, axis=0))
    assert np.linalg.norm(model.estimator_.weights_out_[goal_neuron] - q[-1]) > 0
    np.testing.assert_allclose(path[-1], q[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.arrival_.goal_state[goal_neuron], q[-1], atol=1e-12)


def test_the_step_reach_is_the_longest_training_step():
    t = np.linspace(0.0, 1.0, 40) ** 2  # steps grow along the path: the last is the longest
    q = np.column_stack([t, 0.5 * t])
    model = TrajectoryModel(random_state=0, n_iter=20, output="llm").fit(q, cyclic=False)
    longest = float(np.max(np.linalg.norm(np.diff(q, axis=0), axis=1)))
    assert model.arrival_.step_reach == pytest.approx(longest, rel=1e-9)


def test_successors_follow_the_training_order():
    # winners 0 0 1 1 2 | 3 3 4 in two sequences; no move crosses from one to the next
    winners = np.array([0, 0, 1, 1, 2, 3, 3, 4])
    seq = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    w_in = np.arange(6.0)[:, None]
    succ = _successors(winners, seq, w_in)
    # 0 -> 1 -> 2 and 3 -> 4; 2 and 4 end their sequences and 5 wins nothing: each takes the
    # successor of its nearest neuron that is left (1 -> 2 for neuron 2, 3 -> 4 for 4 and 5)
    np.testing.assert_array_equal(succ, [1, 2, 2, 4, 4, 4])


class _Fake:
    """A fast predictor returning a fixed output, winner and distance."""

    def __init__(self, y, winner, distance):
        self.y, self.winner, self.distance = np.asarray(y, float), winner, distance

    def predict(self, x):
        return self.y


def test_an_input_out_of_reach_reads_the_winner_and_a_stall_reads_the_successor():
    from types import SimpleNamespace

    w_out = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    ksom = SimpleNamespace(weights_out_=w_out, output="ksom")
    llm = SimpleNamespace(weights_out_=w_out, output="llm")
    plain = SimpleNamespace(weights_out_=w_out, output="winner")
    goal_state = np.array([[0.0, 0.0], [0.0, 0.0], [2.5, 2.5]])
    arrival = Arrival(
        np.array([1, 2, 2]), np.array([False, False, True]), 0.5, goal_state, step_reach=1.0
    )
    x = np.array([5.0, 5.0, 5.0, 5.0])
    # KSOM: judged by its input, farther from the winner than the reach (0.5)
    far = arrival.predictor(_Fake([9.0, 9.0], 1, 0.6), ksom)
    np.testing.assert_array_equal(far(x), w_out[1])
    near = arrival.predictor(_Fake([9.0, 9.0], 1, 0.4), ksom)
    np.testing.assert_array_equal(near(x), [9.0, 9.0])
    # LLM: judged by its step from theta(t) = [5, 5], wherever the input is
    runaway = arrival.predictor(_Fake([9.0, 9.0], 1, 0.4), llm)  # a step of 5.7 > 1.0
    np.testing.assert_array_equal(runaway(x), w_out[1])
    off_data = arrival.predictor(_Fake([5.5, 5.5], 1, 0.6), llm)  # out of reach, step 0.71
    np.testing.assert_array_equal(off_data(x), [5.5, 5.5])
    stall = arrival.predictor(_Fake([0.0, 0.0], 0, 0.0), plain)
    np.testing.assert_array_equal(stall(np.zeros(4)), w_out[1])  # moves on to neuron 1
    goal = arrival.predictor(_Fake([2.0, 2.0], 2, 0.0), plain)
    # the goal neuron emits the recorded goal, not its prototype [2, 2]
    np.testing.assert_array_equal(goal(np.full(4, 2.0)), [2.5, 2.5])


def test_cyclic_models_have_no_arrival_rules():
    t = np.linspace(0, 2 * np.pi, 30, endpoint=False)
    q = np.column_stack([np.cos(t), np.sin(2 * t)])
    model = TrajectoryModel(random_state=0, n_iter=20).fit(q, cyclic=True)
    assert model.arrival_ is None


def test_the_rules_survive_save_and_pickle(tmp_path):
    q, model, path = _coarse_path("winner", *CASES[1])
    model.save(tmp_path / "m.npz")
    for again in (load(tmp_path / "m.npz"), pickle.loads(pickle.dumps(model))):
        np.testing.assert_array_equal(again.arrival_.successor, model.arrival_.successor)
        np.testing.assert_array_equal(again.rollout(again.start_histories_[0], len(path)), path)


# ---------------------------------------------------------------------- LASA
def _lasa_final_error(method: str, name: str) -> float:
    from vqtam.lfd.bench import LfdProtocol, run_shape

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(run_shape(name, [method], LfdProtocol()).metrics[method]["final"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["GShape", "Leaf_1", "NShape", "PShape", "Snake"])
def test_plain_vqtam_no_longer_stalls_on_lasa(name):
    # before: 19-35 mm from the target (a stall); 0.5-2.3 mm with the arrival rules on the
    # 300-neuron map; the data-sized map the bench now uses ends within 1 mm on all 30
    assert _lasa_final_error("vqtam", name) < 1.0


@pytest.mark.slow
def test_vqtam_llm_stays_within_reach_on_lshape():
    # before: diverged (a final error of 5e14 mm); measured now 0.16 mm
    assert _lasa_final_error("vqtam-llm", "LShape") < 1.0


#: The shapes the arrival rules alone left more than 1 mm from the target on the 300-neuron
#: map (plain VQTAM: GShape, NShape, Multi_Models_3; VQTAM-LLM: the other five).
LEFT = ["GShape", "NShape", "Multi_Models_3", "Angle", "Multi_Models_2", "Zshape", "Sine", "Snake"]


@pytest.mark.slow
@pytest.mark.parametrize("method", ["vqtam", "vqtam-llm", "vqtam-ksom"])
@pytest.mark.parametrize("name", LEFT)
def test_every_vqtam_output_ends_within_1_mm_on_the_data_sized_map(method, name):
    # 300 neurons: 1.1-2.3 mm (a goal neuron off the target, circling, arriving late)
    assert _lasa_final_error(method, name) <= 1.0


@pytest.mark.slow
def test_the_bench_map_draws_no_map_size_warning():
    from vqtam.lfd.data import load_lasa, resample
    from vqtam.lfd.methods import make_method
    from vqtam.sizing import MapSizeWarning

    demos = [resample(p, 100) for p in load_lasa("GShape").positions][:6]
    with warnings.catch_warnings():
        warnings.simplefilter("error", MapSizeWarning)  # the 300-neuron map warned here
        make_method("vqtam").fit(demos, random_state=0)
