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
loop can run away without bound. Where the local model extrapolates, the rollout reads the
winner's own output (eq. 10), which lies among the training outputs, so the loop comes back
into the region it knows. Each output is judged by what it extrapolates from:

- the LLM (one winner's linear model) by what it *does*: its predicted step
  :math:`\lVert \hat{\mathbf{y}}(t+1) - \mathbf{y}(t) \rVert` longer than the map's *step
  reach*, the longest step of the training pairs (every step the map was taught is within
  it). An input off the demonstrations with a step like theirs is left to the local model,
  which is what it is for (LASA's held-out demonstration starts off every training one);
  a runaway's steps grow, and the first too long is cut back to the prototype;
- the KSOM (a ridge fit on the K nearest prototypes, refitted per input) by where its input
  is: farther from its winner than the map's *reach*, the largest distance of a training
  input to its winner (eq. 6's metric). Judged by its step instead it arrives late on LASA's
  Leaf_2 (more than 1 mm from the target), and the input reach costs it no NRMSE where its closed
  loop arrives anyway (tests/test_lfd_nrmse_pin.py).

**A goal neuron off the goal.** The neuron that wins a goal window holds the closed loop
(``hold_goal``), but its prototype is pulled by the neighbourhood towards the states around
it: on a map coarser than its data it holds still 1-2 mm from the target (LASA's GShape and
NShape on 300 neurons). The model knows the final states of its demonstrations, as a DMP is
given its goal: a goal neuron emits the goal it stands for, the mean final state of the
demonstrations whose goal window it wins, instead of its smoothed prototype.

The rules only act where the plain closed loop is wrong (a repeated input off the goal, a
local output that extrapolates); cyclic models do not use them, so the paper's eights are
unchanged.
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
    step_reach : float
        Largest step ||theta(t + 1) - theta(t)|| of a training pair,
        units of the states (the LLM's extrapolation test); infinite: never cut.
    """

    successor: np.ndarray
    goal: np.ndarray
    reach: float
    goal_state: np.ndarray
    step_reach: float = float("inf")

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
        x_in, x_out, seq, _ = delay_embed(held, memory, cyclic=False, return_index=True, lag=lag)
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
        # the step of every training pair, theta(t + 1) - theta(t) (x_in starts with theta(t))
        steps = np.linalg.norm(x_out - x_in[:, : finals.shape[1]], axis=1)
        return cls(successor, goal, float(np.sqrt(np.max(d2))), goal_state, float(np.max(steps)))

    def predictor(self, fast, estimator) -> Callable:
        """``fast.predict`` with the three rules, for :func:`vqtam.rollout.rollout_delay_line`.

        Parameters
        ----------
        fast : vqtam.fastpath.FastPredictor
            The compiled predictor of ``estimator`` (the map of the model).
        estimator : vqtam.VQTAM
            Its ``weights_out_`` (n_neurons, n_dims) are the prototypes read; the step reach
            applies to its ``output`` "llm", the input reach to any other local output
            ("ksom"); the winner readout (eq. 10) does not extrapolate.
        """
        weights_out = estimator.weights_out_
        extrapolates = estimator.output not in (None, "winner")
        by_step = estimator.output == "llm"
        n_dims = weights_out.shape[1]

        def predict(x: np.ndarray) -> np.ndarray:
            y = fast.predict(x)
            i = fast.winner
            if extrapolates:
                if by_step:
                    out = np.linalg.norm(y - x[:n_dims]) > self.step_reach
                else:
                    out = fast.distance > self.reach
                if out:
                    y = weights_out[i]
            if self.goal[i]:
                return self.goal_state[i]  # a goal neuron emits the goal it stands for
            if np.array_equal(y, x[:n_dims]):
                y = weights_out[self.successor[i]]  # a stall off the goal: move on
            return y

        return predict
