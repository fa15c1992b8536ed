"""A context :class:`vqtam.TrajectoryModel` bound to one of its trajectories."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SelectedTrajectory"]


class SelectedTrajectory:
    """A context TrajectoryModel bound to one label (see :meth:`TrajectoryModel.select`).

    Offers the model interface of the robot loop and the study: ``memory``, ``n_dims_``,
    ``predict_next(history)``, ``rollout(...)``, ``novelty(history)``, ``winner(history)``,
    ``start_histories_`` and ``training_sequences_`` (of this trajectory only),
    ``estimator_``, ``cyclic_``.
    """

    def __init__(self, model: Any, label: int) -> None:
        # ``model`` is a fitted context TrajectoryModel; it is not imported here, so that
        # this module stays one floor below vqtam.trajectory (which returns it from select).
        self.model = model
        self.label = label
        self.memory = model.memory
        self.lag_ = model.lag_
        self.n_history_ = model.n_history_
        self.n_dims_ = model.n_dims_
        self.estimator_ = model.estimator_
        self.cyclic_ = model.cyclic_
        self.start_histories_ = [model.start_histories_[label]]
        self.training_sequences_ = [model.training_sequences_[label]]

    def __repr__(self) -> str:
        return f"{self.model!r}.select({self.label})"

    def predict_next(self, history) -> np.ndarray:
        """Next state for ``history`` (memory, n_dims) on this trajectory."""
        return self.model.predict_next(history, label=self.label)

    def predict(self, histories) -> np.ndarray:
        """One-step predictions for (n, memory, n_dims) histories."""
        return self.model.predict(histories, label=self.label)

    def rollout(self, initial_history, n_steps, noise_std=0.0, random_state=None):
        """Free-running reproduction of this trajectory; see :meth:`TrajectoryModel.rollout`."""
        return self.model.rollout(
            initial_history,
            n_steps,
            noise_std=noise_std,
            random_state=random_state,
            label=self.label,
        )

    def novelty(self, history) -> float:
        """Distance to the winner; see :meth:`TrajectoryModel.novelty`."""
        return self.model.novelty(history, label=self.label)

    def winner(self, history) -> int:
        """Winning neuron; see :meth:`TrajectoryModel.winner`."""
        return self.model.winner(history, label=self.label)

    def fast_path(self):
        """The compiled predictor of this trajectory; see :meth:`TrajectoryModel.fast_path`."""
        return self.model.fast_path(label=self.label)
