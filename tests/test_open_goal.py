"""Open trajectories arrive: the goal of a ``cyclic=False`` fit is a fixed point (issue 18).

Behavioural: for several generated open shapes, every output (winner, LLM, KSOM) and the
look-up table roll out past the end of the trajectory, reach its last state and stay there.
"""

import numpy as np
import pytest

from vqtam import TrajectoryModel
from vqtam.baselines import LookupTable
from vqtam.memory import GOAL_WINDOWS, hold_goal

#: Extra steps rolled out after the trajectory's end.
AFTER = 40


def open_shape(a: np.ndarray, n: int = 90) -> np.ndarray:
    """A smooth open 2-D stroke from 3 x 2 coefficients in [-1, 1] (a chirp and a bend)."""
    t = np.linspace(0.0, 1.0, n)
    x = np.sin(2 * np.pi * (0.4 + 0.4 * abs(a[0, 0])) * t + a[1, 0]) + a[2, 0] * t
    y = np.cos(np.pi * (0.5 + abs(a[0, 1])) * t) + a[1, 1] * t**2 + 0.3 * a[2, 1] * t
    return np.column_stack([x, y])


def test_hold_goal_teaches_the_all_goal_window():
    seq = np.arange(10.0).reshape(5, 2)
    held = hold_goal([seq], n_history=3)[0]
    assert held.shape == (5 + GOAL_WINDOWS * 3, 2)
    np.testing.assert_array_equal(held[:5], seq)
    np.testing.assert_array_equal(held[5:], np.repeat(seq[-1:], GOAL_WINDOWS * 3, axis=0))


#: 30 generated open strokes (coefficients, seed), fixed so that the verdict is no draw.
_RNG = np.random.default_rng(2026)
CASES = [(_RNG.uniform(-1, 1, (3, 2)), int(_RNG.integers(0, 100))) for _ in range(30)]
#: How many of the 30 must settle, per output: all of them (KSOM: 22 before the map's reach
#: bounded its extrapolation, 27 with the reach, 30 once a goal neuron emits its goal;
#: docs/core.md).
MUST_SETTLE = {"winner": 30, "llm": 30, "ksom": 30}


def settled(path: np.ndarray, q: np.ndarray) -> bool:
    """``path`` ends within 1 % of the stroke's extent of its last state, and at rest there
    (every step of the last AFTER / 2 below 0.1 % of the extent)."""
    extent = float(np.ptp(q, axis=0).max())
    steps = np.linalg.norm(np.diff(path[-AFTER // 2 :], axis=0), axis=1)
    return bool(np.linalg.norm(path[-1] - q[-1]) < 0.01 * extent and steps.max() < 1e-3 * extent)


def settles(output: str, a: np.ndarray, seed: int) -> bool:
    """A rollout past the end of stroke ``a`` learned with ``output`` is :func:`settled`."""
    q = open_shape(a)
    model = TrajectoryModel(output=output, random_state=seed).fit(q, cyclic=False)
    return settled(model.rollout(model.start_histories_[0], len(q) - model.n_history_ + AFTER), q)


@pytest.mark.parametrize("output", ["winner", "llm", "ksom"])
def test_rollout_settles_on_the_final_state(output):
    n = sum(settles(output, a, seed) for a, seed in CASES)
    assert n >= MUST_SETTLE[output], f"{output}: {n} of {len(CASES)} settle"


def test_the_settling_check_sees_a_rollout_that_runs_away():
    q = open_shape(np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.75]]))
    away = np.vstack([q, q[-1] + np.outer(np.arange(1, AFTER + 1), [0.05, 0.0])])
    assert not settled(away, q)
    assert settled(np.vstack([q, np.repeat(q[-1:], AFTER, axis=0)]), q)


def test_ksom_stays_within_the_maps_reach():
    # this KSOM fit ran 20 units past a goal 1 unit away before the rollout kept to the map's
    # reach (vqtam._trajectory_arrival); now it settles
    assert settles("ksom", np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.75]]), 0)


def test_lookup_table_stays_on_the_final_state():
    q = open_shape(np.array([[0.3, -0.5], [0.8, 0.1], [-0.4, 0.6]]))
    table = LookupTable(memory=2).fit(q)
    path = table.rollout(table.start_histories_[0], len(q) + AFTER)
    np.testing.assert_allclose(path[-AFTER:], np.repeat(q[-1:], AFTER, axis=0), atol=1e-12)


def test_cyclic_fit_is_unchanged():
    """A closed trajectory has no goal: its training pairs are the cyclic ones only."""
    t = np.linspace(0, 2 * np.pi, 30, endpoint=False)
    q = np.column_stack([np.cos(t), np.sin(2 * t)])
    model = TrajectoryModel(random_state=0, n_iter=20).fit(q, cyclic=True)
    assert model.estimator_.n_iter_ > 0
    table = LookupTable(memory=2).fit(q, cyclic=True)
    assert len(table.windows_) == len(q)
