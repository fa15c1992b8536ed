r"""How a rollout of an open trajectory arrives: the map's way on, and the region it knows.

An open trajectory (``cyclic=False``) ends at a goal that the map holds
(:func:`vqtam.memory.hold_goal`). Three things still kept a free-running rollout from getting
there, and :class:`Arrival` is the cure of each, learned from the training pairs at ``fit``:

**A fixed point away from the goal.** With the winner readout (eq. 10) a neuron i whose
output, fed back, wins i again, :math:`i^* ([\mathbf{w}^{out}_i, \dots,
\mathbf{w}^{out}_i]) = i`, holds the closed loop on w^out_i forever: the input vector no
longer changes from one step to the next. That happens wherever the map quantises several
successive states into one neuron (its quantisation error exceeds the spacing of the states).
At the goal it is what is wanted; elsewhere it is a stall. The training sequences say where
the movement goes from there: the *successor* of neuron i is the neuron that most often wins
the first training pair after a run of pairs won by i (a transition count on the map, as in
the temporal Kohonen map of Chappell & Taylor 1993, doi:10.1016/S0893-6080(05)80107-0). At
a stall on a neuron that does not hold a goal, the rollout continues with the successor's
output :math:`\mathbf{w}^{out}_{succ(i)}`: it moves on along the learned sequence.

**Extrapolation out of the data.** The local linear outputs (LLM, KSOM) extrapolate from the
winner, :math:`\mathbf{w}^{out}_i + \mathbf{A}_i (\mathbf{x} - \mathbf{w}^{in}_i)`; an input
far outside the training inputs makes the correction as large as its distance, and a closed
loop can run away without bound. The map's *reach* is the largest distance of a training
input to its winner (eq. 6's metric): every input the map was taught lies within it. A
rollout input farther from its winner than that reads the winner's own output (eq. 10), which
lies among the training outputs, so the loop comes back into the region it knows.

**A goal neuron off the goal.** The neuron that wins a goal window holds the closed loop
(``hold_goal``), but its prototype is pulled by the neighbourhood towards the states around
it: on a map coarser than its data it holds still 1-2 mm from the target (LASA's GShape and
NShape on 300 neurons). The model knows the final states of its demonstrations, as a DMP is
given its goal: a goal neuron emits the goal it stands for, the mean final state of the
demonstrations whose goal window it wins, instead of its smoothed prototype.

The rules only act where the plain closed loop is wrong (a repeated input off the goal, an
input out of reach); cyclic models do not use them, so the paper's eights are unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .memory import delay_embed, history_length, hold_goal

__all__ = ["Arrival"]


def _successors(winners: np.ndarray, sequence: np.ndarray, weights_in: np.ndarray) -> np.ndarray:
    """Per neuron, the neuron the training pairs most often move on to (itself if none).

    Neurons that no training pair leaves (they win none, or only the end of sequences) take
    the successor of the nearest neuron (in w^in) that is left; without any, themselves.
    """
    n = len(weights_in)
    same_seq = sequence[1:] == sequence[:-1]
    moves = same_seq & (winners[1:] != winners[:-1])
    # transition counts as (source, destination) pairs: memory grows with the moves, not n^2
    pairs, counts = np.unique(
        winners[:-1][moves] * np.int64(n) + winners[1:][moves], return_counts=True
    )
    src, dst = pairs // n, pairs % n
    order = np.lexsort((-counts, src))  # per source, the most frequent destination first
    first = np.ones(len(order), dtype=bool)
    first[1:] = src[order][1:] != src[order][:-1]
    succ = np.arange(n)
    succ[src[order][first]] = dst[order][first]
    left = np.zeros(n, dtype=bool)
    left[src] = True
    if left.any() and not left.all():
        from scipy.spatial import cKDTree

        known = np.flatnonzero(left)
        _, nearest = cKDTree(weights_in[known]).query(weights_in[~left])
        succ[~left] = succ[known[nearest]]
    return succ


@dataclass(frozen=True)
class Arrival:
    """The successor of every neuron, the neurons that hold a goal, and the map's reach.

    Attributes
    ----------
    successor : ndarray of int, shape (n_neurons,)
        succ(i): where the training sequences go from neuron i.
    goal : ndarray of bool, shape (n_neurons,)
        Neurons that win a goal window (the final state held, ``hold_goal``).
    goal_state : ndarray, shape (n_neurons, n_dims)
        Per goal neuron, the mean final state of the sequences whose goal window it wins
        (units of the states); zero for the other neurons (never read).
    reach : float
        Largest distance of a training input to its winner, units of the states.
    """

    successor: np.ndarray
    goal: np.ndarray
    reach: float
    goal_state: np.ndarray

    @classmethod
    def of(cls, model) -> Arrival | None:
        """The rules of a fitted :class:`vqtam.TrajectoryModel`; None for a cyclic one."""
        if model.cyclic_:
            return None
        return cls.fit(
            model.estimator_,
            model.context_table_,
            model.training_sequences_,
            model.memory,
            model.lag_,
        )

    @classmethod
    def fit(cls, estimator, table, sequences: list, memory: int, lag: int) -> Arrival:
        """Learn the rules from the map and the open training ``sequences`` (as ``fit`` embeds
        them: the goal held, the context label appended by ``table``)."""
        n_history = history_length(memory, lag)
        held = hold_goal(sequences, n_history)
        x_in, _, seq, _ = delay_embed(held, memory, cyclic=False, return_index=True, lag=lag)
        x_in = np.ascontiguousarray(table.training_columns(x_in, seq))
        winners, d2 = estimator._winners(x_in)
        winners = np.asarray(winners, dtype=np.int64)
        successor = _successors(winners, np.asarray(seq), estimator.weights_in_)
        goal = np.zeros(len(successor), dtype=bool)
        goals = [np.tile(s[-1], memory) for s in sequences]
        goal_in = np.ascontiguousarray(
            table.training_columns(np.array(goals), np.arange(len(sequences)))
        )
        goal_winner = np.asarray(estimator._winners(goal_in)[0], dtype=np.int64)
        goal[goal_winner] = True
        finals = np.array([s[-1] for s in sequences], dtype=float)
        goal_state = np.zeros((len(successor), finals.shape[1]))
        for i in np.unique(goal_winner):
            goal_state[i] = finals[goal_winner == i].mean(axis=0)
        return cls(successor, goal, float(np.sqrt(np.max(d2))), goal_state)

    def predictor(self, fast, estimator) -> Callable:
        """``fast.predict`` with the three rules, for :func:`vqtam.rollout.rollout_delay_line`.

        Parameters
        ----------
        fast : vqtam.fastpath.FastPredictor
            The compiled predictor of ``estimator`` (the map of the model).
        estimator : vqtam.VQTAM
            Its ``weights_out_`` (n_neurons, n_dims) are the prototypes read; the reach
            applies to its local outputs (``output`` "llm" or "ksom"), which extrapolate.
        """
        weights_out = estimator.weights_out_
        extrapolates = estimator.output not in (None, "winner")
        n_dims = weights_out.shape[1]

        def predict(x: np.ndarray) -> np.ndarray:
            y = fast.predict(x)
            i = fast.winner
            if extrapolates and fast.distance > self.reach:
                y = weights_out[i]
            if self.goal[i]:
                return self.goal_state[i]  # a goal neuron emits the goal it stands for
            if np.array_equal(y, x[:n_dims]):
                y = weights_out[self.successor[i]]  # a stall off the goal: move on
            return y

        return predict
