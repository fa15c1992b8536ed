"""Choosing a trajectory model's settings with scikit-learn: score, splitter, scorer.

A trajectory model's "samples" are whole demonstrations: ``fit(demos)`` takes a list of
(n_states, n_dims) arrays, so scikit-learn's searches index that list, and cross-validation
must hold out whole demonstrations. :class:`LeaveOneDemonstrationOut` does that;
:class:`TrajectoryScoreMixin` gives every model (``TrajectoryModel`` and the baselines) the same
``score``::

    from sklearn.model_selection import GridSearchCV
    search = GridSearchCV(TrajectoryModel(random_state=0), {"memory": [1, 2, 3]},
                          cv=LeaveOneDemonstrationOut())
    search.fit(demos, cyclic=True)          # demos: a list of recorded trajectories

``score`` is the *one-step* error: minus the RMSE of the next-state predictions (eq. 13) over
every window of the held-out demonstrations, in the units of the states (radians for joints);
higher is better and 0 is perfect, as scikit-learn expects. :func:`rollout_scorer` is the
*free-rollout* error instead (``scoring=rollout_scorer``): minus the NRMSE (eq. 14) of the
reproduction started from each held-out demonstration's first window.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from sklearn.model_selection import BaseCrossValidator

from ._validation import check_fitted
from .memory import as_sequences, delay_embed, drop_closure, history_length

__all__ = ["LeaveOneDemonstrationOut", "TrajectoryScoreMixin", "rollout_scorer"]


def _demonstrations(X: Any) -> list:
    if isinstance(X, np.ndarray) or not isinstance(X, (list, tuple)):
        raise ValueError(
            "cross-validation over demonstrations needs a list of trajectories (each an "
            f"array (n_states, n_dims)), got {type(X).__name__}; wrap one trajectory as [q]"
        )
    if len(X) < 2:
        raise ValueError(f"leave-one-out needs at least 2 demonstrations, got {len(X)}")
    return list(X)


class LeaveOneDemonstrationOut(BaseCrossValidator):
    """Each demonstration in turn is the test set; the others train the model."""

    def get_n_splits(self, X: Any = None, y: Any = None, groups: Any = None) -> int:
        """Number of demonstrations in ``X`` (a list of trajectories)."""
        if X is None:
            raise ValueError("get_n_splits needs X, the list of demonstrations")
        return len(_demonstrations(X))

    def _iter_test_indices(self, X: Any = None, y: Any = None, groups: Any = None) -> Iterator:
        yield from range(len(_demonstrations(X)))


class TrajectoryScoreMixin:
    """``score``: minus the one-step RMSE on held-out demonstrations (higher is better).

    A model using it sets ``memory``, ``n_dims_``, ``cyclic_`` and ``training_sequences_`` in
    ``fit`` and has ``predict(histories)``; ``lag_`` (spaced taps) and ``context_scale_`` (a
    label per trajectory) are used when present.
    """

    def _windows(self, trajectories) -> list[tuple[np.ndarray, np.ndarray]]:
        check_fitted(self, "training_sequences_")
        lag = int(getattr(self, "lag_", 1))
        span = history_length(self.memory, lag)
        out = []
        for seq in as_sequences(trajectories, "trajectories"):
            if seq.shape[1] != self.n_dims_:
                raise ValueError(
                    f"X has {seq.shape[1]} features, but {type(self).__name__} is expecting "
                    f"{self.n_dims_} features as input (the dimensions of a state)"
                )
            seq = drop_closure(seq) if self.cyclic_ else seq
            _, x_out, _, t = delay_embed(seq, span, cyclic=self.cyclic_, return_index=True)
            idx = (t[:, None] - np.arange(span)[::-1][None, :]) % len(seq)
            out.append((seq[idx], x_out))
        return out

    def score(self, X, y=None) -> float:
        """Minus the RMSE of the one-step predictions on the demonstrations ``X``.

        Parameters
        ----------
        X : array_like, shape (n_states, n_dims), or list of such arrays
            Held-out demonstrations, embedded as in ``fit`` (the fitted ``cyclic_``). For a
            model with a context, exactly one per training label, in label order.
        y : ignored

        Returns
        -------
        float
            -sqrt(mean over windows and dimensions of (theta_hat(t+1) - theta(t+1))^2), units
            of the states; 0 is perfect.
        """
        pairs = self._windows(X)
        context = getattr(self, "context_scale_", None) is not None
        if context and len(pairs) != self.n_labels_:
            raise ValueError(
                f"a model with a context scores one trajectory per label: expected "
                f"{self.n_labels_}, got {len(pairs)}"
            )
        sq, n = 0.0, 0
        for label, (histories, successors) in enumerate(pairs):
            pred = self.predict(histories, label=label) if context else self.predict(histories)
            sq += float(np.sum((pred - successors) ** 2))
            n += successors.size
        return -float(np.sqrt(sq / n))


def rollout_scorer(model: Any, X: Any, y: Any = None) -> float:
    """Minus the mean NRMSE (eq. 14) of free rollouts from each demonstration's start.

    For ``GridSearchCV(..., scoring=rollout_scorer)``: each held-out demonstration is
    reproduced from its first window for as many states as it has, and compared with itself.
    """
    from .metrics import nrmse

    check_fitted(model, "training_sequences_")
    lag = int(getattr(model, "lag_", 1))
    span = history_length(model.memory, lag)
    errors = []
    for seq in as_sequences(X, "X"):
        seq = drop_closure(seq) if model.cyclic_ else seq
        if model.cyclic_:
            start = seq[(np.arange(-span + 1, 1)) % len(seq)]
            target = np.vstack([seq[1:], seq[:1]])
        else:
            start, target = seq[:span], seq[span:]
        path = model.rollout(start, len(target))
        errors.append(float(nrmse(target, path)))
    return -float(np.mean(errors))
