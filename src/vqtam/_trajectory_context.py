"""The trajectory label of :class:`vqtam.TrajectoryModel`: several trajectories in one map.

With ``context="label"`` (or a positive number) the input vector is x_in = [delay vector
(eq. 12), one-hot label scaled by ``scale``], in the spirit of the CTH network's fixed context;
a prediction then names the trajectory to follow (``label=``). :class:`ContextTable` is that
table: fitted from the training inputs, it gives the context part of x_in for a label and
checks the label. A fitted model holds one (``context_table_``); it knows nothing of the model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import check_int, check_real
from .memory import delay_vector

__all__ = ["ContextTable", "context_scale"]


def context_scale(context: Any, x_in: np.ndarray) -> float | None:
    """The value of the label's one-hot entry for the parameter ``context``.

    None without context, the number given, or for ``"label"`` twice the extent of the
    training inputs ``x_in`` (n_pairs, d_in) (1 if they have none), so that a label outweighs
    any state difference.
    """
    if context is None:
        return None
    if isinstance(context, str):
        if context != "label":
            raise ValueError(
                f"context must be None, 'label' or a positive number, got {context!r}"
            )
        extent = float(np.linalg.norm(np.ptp(x_in, axis=0)))
        return 2.0 * extent if extent > 0 else 1.0
    return check_real(context, "context", low=0.0, low_open=True)


@dataclass(frozen=True)
class ContextTable:
    """The one-hot labels of a fitted model's training trajectories.

    Parameters
    ----------
    scale : float or None
        Value of a label's entry in x_in, units of the states; None: the model has no
        context (x_in is the delay vector alone).
    n_labels : int
        Training trajectories (labels 0 .. n_labels - 1).
    """

    scale: float | None
    n_labels: int

    @classmethod
    def fit(cls, context: Any, x_in: np.ndarray, n_labels: int) -> ContextTable:
        """The table for the parameter ``context`` and the training inputs x_in."""
        return cls(context_scale(context, x_in), int(n_labels))

    @property
    def width(self) -> int:
        """Entries the context adds to x_in (0 without context)."""
        return 0 if self.scale is None else self.n_labels

    def training_columns(self, x_in: np.ndarray, sequence: np.ndarray) -> np.ndarray:
        """x_in (n_pairs, d) with each pair's label appended (``sequence``: its trajectory)."""
        if self.scale is None:
            return x_in
        return np.hstack([x_in, self.scale * np.eye(self.n_labels)[sequence]])

    def vector(self, label: Any) -> np.ndarray:
        """The context part of x_in for ``label`` (empty without context), shape (width,)."""
        if self.scale is None:
            if label is not None:
                raise ValueError("label is only meaningful for a model fitted with a context")
            return np.empty(0)
        if label is None:
            raise ValueError(
                f"this model was fitted with a context: pass label=0 .. {self.n_labels - 1} "
                "(the index of the training trajectory), or use select(label)"
            )
        label = check_int(label, "label", minimum=0)
        if label >= self.n_labels:
            raise ValueError(
                f"label must be < {self.n_labels} (the number of training trajectories), "
                f"got {label}"
            )
        c = np.zeros(self.n_labels)
        c[label] = self.scale
        return c

    def input(self, history: np.ndarray, lag: int, label: Any) -> np.ndarray:
        """x_in = [delay vector (eq. 12), context] for a checked history."""
        return np.concatenate([delay_vector(history, lag), self.vector(label)])

    def inputs(self, histories: np.ndarray, lag: int, label: Any) -> np.ndarray:
        """x_in for many checked histories (n, (memory - 1) lag + 1, n_dims) -> (n, d_in)."""
        x = np.ascontiguousarray(histories[:, ::-1, :][:, :: int(lag)].reshape(len(histories), -1))
        return np.hstack([x, np.tile(self.vector(label), (len(x), 1))])
