r"""The predictive look-up table: the walk-through (teach-pendant) method made predictive.

The conventional walk-through method stores the taught positions and plays them back in batch
(section 3.1 of the paper). Its predictive variant, the baseline of the paper's noise test
(Fig. 4b), stores every (window -> successor) pair of the training trajectories, with the same
tapped delay line as VQTAM (eq. 12),

.. math:: \mathbf{x}^{in}(t) = [\boldsymbol\theta(t), \dots, \boldsymbol\theta(t - n + 1)]
          \;\mapsto\; \boldsymbol\theta(t + 1),

and recalls the successor of the stored window nearest to the current one,

.. math:: \hat{\boldsymbol\theta}(t+1) = \boldsymbol\theta(j^* + 1), \qquad
          j^* = \arg\min_j \|\mathbf{x}^{in} - \mathbf{x}^{in}(j)\|

(Euclidean distance on the delay vector; ties go to the first stored window). It is VQTAM with
one "neuron" per training pair and no training: exact on the training windows, with no
topological ordering to soften a wrong recall under noise.

Its only setting is ``memory``, the order of the delay line that every model here shares; it has
no training parameters (``n_training_parameters = 0``), in the same way as the paper counts
VQTAM's parameters without its memory order.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from sklearn.base import BaseEstimator

from .._validation import check_fitted
from ..memory import delay_embed, delay_vector, hold_goal
from ..model_selection import TrajectoryScoreMixin
from ..trajectory import prepare_sequences
from ._common import DelayLineModel, restore_sequences, sequences_state

__all__ = ["LookupTable"]

# Elements of the (queries x pairs x d_in) difference block per chunk of brute-force search.
_CHUNK_ELEMENTS = 1 << 22


class LookupTable(TrajectoryScoreMixin, DelayLineModel, BaseEstimator):
    """Stored (window -> successor) pairs; the nearest stored window recalls its successor.

    Parameters
    ----------
    memory : int, default=2
        n_theta, the number of past states in the window (eq. 12). With 1, a crossing via point
        that is visited twice has two stored successors and the first one always wins.

    Attributes
    ----------
    windows_ : ndarray, shape (n_pairs, memory * n_dims)
        The stored delay vectors x_in(t), newest state first, in training order.
    successors_ : ndarray, shape (n_pairs, n_dims)
        theta(t + 1) for each stored window.
    n_dims_ : int
        Size of one state.
    start_histories_ : list of ndarray, shape (memory, n_dims)
        First window of each training sequence (for cyclic ones the window that ends at state
        0), the operator's initial state for a rollout.
    training_sequences_ : list of ndarray
        The sequences the table was built from (closing repeats removed when cyclic).
    cyclic_ : bool

    Examples
    --------
    >>> import numpy as np
    >>> from vqtam.baselines import LookupTable
    >>> t = np.linspace(0, 2 * np.pi, 9)[:-1]
    >>> circle = np.column_stack([np.cos(t), np.sin(t)])
    >>> table = LookupTable(memory=2).fit(circle, cyclic=True)
    >>> path = table.rollout(table.start_histories_[0], n_steps=8)
    >>> bool(np.allclose(path, np.roll(circle, -1, axis=0)))
    True
    """

    #: Parameters to be chosen before training (none: ``memory`` is the shared model order).
    training_parameters: ClassVar[tuple[str, ...]] = ()
    #: Number of training parameters, for the study's cost table (E7).
    n_training_parameters: ClassVar[int] = 0

    def __init__(self, memory: int = 2) -> None:
        self.memory = memory

    def __repr__(self) -> str:
        return f"LookupTable(memory={self.memory!r})"

    def fit(self, trajectories, cyclic: bool = False) -> LookupTable:
        """Store every (window -> successor) pair of the training trajectories.

        Parameters
        ----------
        trajectories : array_like, shape (n_states, n_dims), or list of such arrays
            States in time order (radians for joint angles). No window crosses from one
            trajectory to the next.
        cyclic : bool, default=False
            Closed trajectories: the successor of the last state is the first. A last state
            equal to the first (as in the paper's eights) is a repeat, not a transition.

        Returns
        -------
        self
        """
        memory, cyclic, seqs, training, starts = prepare_sequences(
            trajectories, self.memory, cyclic
        )
        if not cyclic:  # the goal of an open trajectory is where the table stays
            seqs = hold_goal(seqs, memory)
        x_in, x_out = delay_embed(seqs, memory, cyclic=cyclic)
        self.windows_ = x_in
        self.successors_ = x_out
        self.n_dims_ = training[0].shape[1]
        self.cyclic_ = cyclic
        self.start_histories_ = starts
        self.training_sequences_ = training
        return self

    # ------------------------------------------------------------------ recall
    def _nearest(self, x_in: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index of the nearest stored window (first on ties) and the squared distance."""
        n_pairs, d_in = self.windows_.shape
        chunk = max(1, _CHUNK_ELEMENTS // max(1, n_pairs * d_in))
        idx = np.empty(len(x_in), dtype=np.intp)
        dist = np.empty(len(x_in))
        for start in range(0, len(x_in), chunk):
            block = x_in[start : start + chunk]
            d2 = ((block[:, None, :] - self.windows_[None, :, :]) ** 2).sum(axis=2)
            best = d2.argmin(axis=1)  # argmin returns the first of equal minima
            idx[start : start + chunk] = best
            dist[start : start + chunk] = d2[np.arange(len(block)), best]
        return idx, dist

    def _predict_vectors(self, x_in: np.ndarray) -> np.ndarray:
        idx, _ = self._nearest(x_in)
        return self.successors_[idx]

    def nearest(self, history) -> int:
        """Row of ``windows_`` nearest to a history (memory, n_dims), the first one on ties."""
        h = self._check_history(history)
        return int(self._nearest(delay_vector(h)[None, :])[0][0])

    def novelty(self, history) -> float:
        """Distance of the history's delay vector to the nearest stored window (state units).

        0 on every training window; the robot supervisor can stop reproduction when it grows.
        """
        h = self._check_history(history)
        return float(np.sqrt(self._nearest(delay_vector(h)[None, :])[1][0]))

    # ------------------------------------------------------------------ persistence
    def _get_state(self) -> tuple[dict, dict]:
        check_fitted(self, "training_sequences_")
        meta, arrays = sequences_state(self)
        arrays["windows"] = self.windows_
        arrays["successors"] = self.successors_
        return meta, arrays

    @classmethod
    def _from_state(cls, meta: dict, arrays: dict) -> LookupTable:
        model = cls(memory=int(meta["memory"]))
        restore_sequences(model, meta, arrays)
        windows = np.asarray(arrays["windows"], dtype=np.float64)
        successors = np.asarray(arrays["successors"], dtype=np.float64)
        d_in = model.memory * model.n_dims_
        if (
            windows.ndim != 2
            or windows.shape[1] != d_in
            or successors.shape != (len(windows), model.n_dims_)
        ):
            raise ValueError(
                f"model file is inconsistent: windows {windows.shape} and successors "
                f"{successors.shape} for memory {model.memory} and {model.n_dims_} dimensions"
            )
        model.windows_ = windows
        model.successors_ = successors
        return model
