"""The novelty rule on an arm with revolute and prismatic joints: the two kinds judged apart.

The novelty of a history is the distance of its input vector x_in to the winner (eq. 6, the
model's masked metric). On an arm with both kinds of joint that distance sums radians and
metres, which vqtam never does; the winner stays the model's (eq. 6 is its own metric), but
the residual r = x_in - w_in[winner] is split by the kind of each column and judged per kind:
the rule stops when the revolute part's norm exceeds the revolute threshold (rad) or the
prismatic part's norm exceeds the prismatic threshold (m).

Layout of x_in (:meth:`vqtam.TrajectoryModel._row`, eq. 12): ``memory`` taps of ``n_dims``
joints, newest first (column c is joint ``c % n_dims``), then the context label columns of a
model with a context; the label columns belong to neither kind and are left out.

``"auto"`` thresholds per kind: ``factor`` x that kind's mean residual norm over the training
inputs (the per-kind quantisation error, from ``model.training_sequences_`` embedded as the
model embeds them) + ``margin`` (the angle margin in rad on the revolute part, the same
number in mm on the prismatic part, as :func:`vqtam.robot.plants.joint_units.per_joint`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..plants.joint_units import per_joint

__all__ = ["KINDS", "NoveltySplit", "split_for"]

#: The two parts of the residual, in the order of :meth:`NoveltySplit.norms`: (name, unit).
KINDS = (("revolute", "rad"), ("prismatic", "m"))


class NoveltySplit:
    """Per-kind norms of the residual of x_in to its winner, for one fitted model.

    Parameters
    ----------
    model : vqtam.TrajectoryModel (or one bound to a label by ``select``)
    prismatic : array_like of bool, shape (n_dims,)
        Which joints are prismatic (metres); the others are revolute (radians).
    """

    def __init__(self, model: Any, prismatic: Any) -> None:
        base = getattr(model, "model", model)  # a SelectedTrajectory: its model and label
        self.model, self.label = base, getattr(model, "label", None)
        est = base.estimator_
        self.weights = np.asarray(est.weights_in_, dtype=float)  # (n_neurons, d_in)
        d_in = self.weights.shape[1]
        pris = np.asarray(prismatic, dtype=bool)
        n_delay = d_in - int(base.context_table_.width)
        if n_delay % pris.size or n_delay <= 0:
            raise ValueError(
                f"prismatic must have one entry per state dimension (the delay vector has "
                f"{n_delay} columns), got {pris.size}"
            )
        mask = np.asarray(est._winner_mask[:d_in], dtype=float)
        kind = np.full(d_in, -1)
        kind[:n_delay] = np.tile(pris, n_delay // pris.size).astype(int)  # 0 rad, 1 m
        #: (2, d_in): the metric's weight of each column in the revolute / prismatic part.
        self.weight = np.vstack([mask * (kind == 0), mask * (kind == 1)])

    def norms(self, x_in: np.ndarray, winner: int) -> np.ndarray:
        """(revolute rad, prismatic m) norms of x_in - w_in[winner], shape (2,)."""
        r = np.asarray(x_in, dtype=float) - self.weights[int(winner)]
        return np.sqrt(self.weight @ (r * r))

    def of_history(self, history: np.ndarray) -> np.ndarray:
        """The per-kind novelty of one history (n_history_, n_dims), shape (2,)."""
        x = self.model._row(history, self.label)
        win = self.model.estimator_._winners(x)[0][0]
        return self.norms(x[0], win)

    def of_fast(self, fast: Any) -> np.ndarray:
        """The per-kind novelty of a fast path's last input (its x_in and winner)."""
        return self.norms(fast.x_in, fast.winner)

    def training_error(self) -> np.ndarray | None:
        """Per-kind mean residual norm over the training inputs, shape (2,); None without
        training data."""
        from ...memory import delay_embed

        m = self.model
        seqs = getattr(m, "training_sequences_", None)
        if not seqs:
            return None
        memory = (self.weights.shape[1] - int(m.context_table_.width)) // int(m.n_dims_)
        x_in, _, seq, _ = delay_embed(
            list(seqs), memory, cyclic=bool(m.cyclic_), return_index=True, lag=int(m.lag_)
        )
        X = np.ascontiguousarray(m.context_table_.training_columns(x_in, seq), dtype=float)
        win = m.estimator_._winners(X, prune=True)[0]
        r = X - self.weights[win]
        return np.sqrt((r * r) @ self.weight.T).mean(axis=0)

    def auto(self, factor: float, margin: float) -> np.ndarray | None:
        """The ``"auto"`` thresholds (rad, m): factor x per-kind error + margin (x deg, x mm)."""
        qe = self.training_error()
        if qe is None:
            return None
        margins = per_joint(margin, [False, True])  # x rad on angles, x mm on sliders
        return factor * qe + margins


def split_for(model: Any, prismatic: Any) -> NoveltySplit | None:
    """A :class:`NoveltySplit` of ``model``, or None when it exposes no input vector to split
    (a model other than a fitted :class:`vqtam.TrajectoryModel`)."""
    base = getattr(model, "model", model)
    need = ("estimator_", "context_table_", "_row", "n_dims_", "lag_", "cyclic_")
    if not all(hasattr(base, a) for a in need):
        return None
    if not hasattr(base.estimator_, "weights_in_"):
        return None
    return NoveltySplit(model, prismatic)
