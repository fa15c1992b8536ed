"""The training set of :class:`vqtam.TrajectoryModel`: demonstrations -> delay-line pairs.

:class:`TrainingSet` is the fitting room's first half: it checks ``fit``'s X as scikit-learn
checks X, splits it into demonstrations, chooses the tap spacing (``lag``, from the data unless
given) and embeds them (eq. 12). :func:`map_params` is the second: the map's parameters from
the preset and the ones given. :func:`fit_model` is the fit itself: the map trained on the
pairs (with the labels of :mod:`vqtam._trajectory_context`), every fitted attribute set.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._trajectory_arrival import Arrival
from ._trajectory_context import ContextTable
from ._validation import _sk_array, check_choice, check_int
from .estimator import VQTAM
from .memory import choose_lag, delay_embed, history_length, hold_goal, prepare_sequences
from .sizing import PAPER, PRESETS, MapSizeWarning, data_sizes, map_size_problem

__all__ = ["TrainingSet", "demonstrations", "fit_model", "map_params"]


def demonstrations(X: Any) -> list[np.ndarray]:
    """``fit``'s X as checked 2-D float64 trajectories: one array, or a list of them.

    A list (or tuple) whose first entry is 2-D, or an array, is a list of demonstrations
    (each must be 2-D: a list of 1-D arrays is refused, never read as the rows of one
    trajectory); anything else (an array, nested lists of numbers) is one trajectory
    (n_states, n_dims). Each is checked as scikit-learn checks X (2-D, real, finite, not
    empty, not sparse), with its phrases ("Reshape your data", "0 sample(s)", ...).
    """
    if (
        isinstance(X, (list, tuple))
        and len(X)
        and (np.ndim(X[0]) == 2 or isinstance(X[0], np.ndarray))
    ):
        return [_sk_array(s, f"X[{i}]") for i, s in enumerate(X)]
    return [_sk_array(X, "X")]


def _lag(lag: Any, preset: str, memory: Any, training: list[np.ndarray], cyclic: bool) -> int:
    if lag is not None:
        return check_int(lag, "lag", minimum=1)
    if preset == "paper":
        return 1
    return choose_lag(training, check_int(memory, "memory", minimum=1), cyclic)


@dataclass
class TrainingSet:
    """Demonstrations embedded for training.

    Attributes
    ----------
    memory, lag : int
        Taps of the delay line and their spacing (the fitted ``lag_``).
    cyclic : bool
    sequences : list of ndarray, shape (n_states, n_dims)
        As given (a closing repeat still in place).
    training : list of ndarray
        The states learned (closing repeats removed when cyclic).
    starts : list of ndarray, shape ((memory - 1) lag + 1, n_dims)
        First window of each sequence.
    x_in, x_out : ndarray, shape (n_pairs, memory * n_dims) and (n_pairs, n_dims)
        The training pairs (eq. 12).
    sequence : ndarray of int, shape (n_pairs,)
        The demonstration each pair comes from (the context label).
    """

    memory: int
    lag: int
    cyclic: bool
    sequences: list
    training: list
    starts: list
    x_in: np.ndarray
    x_out: np.ndarray
    sequence: np.ndarray

    @classmethod
    def build(cls, X: Any, memory: Any, cyclic: Any, lag: Any, preset: str) -> TrainingSet:
        """Check X, choose the lag (``lag`` None: from the data; 1 for the paper), embed."""
        seqs = demonstrations(X)
        memory, cyclic, seqs, training, _ = prepare_sequences(seqs, memory, cyclic)
        lag = _lag(lag, preset, memory, training, cyclic)
        memory, cyclic, seqs, training, starts = prepare_sequences(seqs, memory, cyclic, lag)
        if not cyclic:  # the goal of an open trajectory is a fixed point of the map
            seqs = hold_goal(seqs, history_length(memory, lag))
        x_in, x_out, seq, _ = delay_embed(seqs, memory, cyclic=cyclic, return_index=True, lag=lag)
        return cls(memory, lag, cyclic, seqs, training, starts, x_in, x_out, seq)

    @property
    def n_dims(self) -> int:
        """Size of one state."""
        return int(self.sequences[0].shape[1])


def map_params(preset: str, given: dict[str, Any], n_pairs: int) -> dict[str, Any]:
    """The VQTAM parameters: the preset's (the paper's, or sized from ``n_pairs``), ``given``
    on top."""
    if preset == "paper":
        base = dict(PAPER)
    else:
        base = data_sizes(n_pairs, given.get("n_neurons"))
    return {**base, **given}


def fit_model(model: Any, X: Any, y: Any, cyclic: Any) -> None:
    """Fit ``model`` (a :class:`vqtam.TrajectoryModel`) on X in place (its ``fit``).

    Sets every fitted attribute (``estimator_``, ``vqtam_params_``, ``context_table_``,
    ``lag_``, ``n_history_``, ``n_dims_``, ``n_features_in_``, ``cyclic_``,
    ``start_histories_``, ``training_sequences_``, ``arrival_``) and warns
    (:class:`vqtam.sizing.MapSizeWarning`, at the caller of ``fit``) with
    :func:`vqtam.sizing.map_size_problem`'s line when the map is too small for its data.
    ``y`` is scikit-learn's target, ignored; a bool there is a ``cyclic`` passed by position.
    """
    if isinstance(y, (bool, np.bool_)):
        raise TypeError(
            f"fit's second argument is y (ignored), got {y!r}: pass cyclic={y!r} by keyword"
        )
    check_choice(model.preset, "preset", PRESETS)
    data = TrainingSet.build(X, model.memory, cyclic, model.lag, model.preset)
    table = ContextTable.fit(model.context, data.x_in, len(data.sequences))
    model.vqtam_params_ = map_params(model.preset, model.params, len(data.x_in))
    x_in = table.training_columns(data.x_in, data.sequence)
    model.estimator_ = VQTAM(**model.vqtam_params_).fit(x_in, data.x_out)
    model.context_table_ = table
    model.lag_ = data.lag
    model.n_history_ = history_length(data.memory, data.lag)
    model.n_dims_ = model.n_features_in_ = data.n_dims
    model.cyclic_ = data.cyclic
    model.start_histories_ = data.starts
    model.training_sequences_ = data.training
    model.arrival_ = Arrival.of(model)
    problem = map_size_problem(model)
    if problem:
        warnings.warn(problem, MapSizeWarning, stacklevel=3)
