"""Noise on the model's input (Fig. 4b): two wrappers around a fitted model.

:class:`InputNoise` noises the whole delay vector x_in (eq. 12) at every step;
:class:`SensorNoise` noises each measurement once and keeps it in the delay line. Both draw
from their own generator, so every wrapped model sees the same noise (paired comparisons).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import as_generator
from ...memory import delay_vector

__all__ = ["InputNoise", "SensorNoise"]


class InputNoise:
    """A model whose input vector gets Gaussian white noise at every step (Fig. 4b).

    ``predict_next(history)`` adds n ~ N(0, noise_std^2 I) to the delay vector x_in (eq. 12)
    and returns the wrapped model's prediction for it; the history itself (what the plant
    measured) is not changed, so the loop feeds back the measured joints as usual. The noise is
    drawn in x_in order from the wrapper's own generator, one vector per call: with the same
    seed every wrapped model sees exactly the same noise (paired comparisons).

    A VQTAM model is queried through its compiled fast path (``FastPredictor.predict``), any
    other model through ``predict_next`` on the noisy history.

    Parameters
    ----------
    model : fitted model with the project's model interface
    noise_std : float
        Standard deviation per component, radians.
    random_state : None, int or Generator
    """

    def __init__(self, model: Any, noise_std: float, random_state: Any = None) -> None:
        self.model = model
        self.noise_std = float(noise_std)
        self.memory = model.memory
        self.n_dims_ = model.n_dims_
        self.start_histories_ = model.start_histories_
        self._rng = as_generator(random_state)
        fast = None
        if hasattr(model, "estimator_") and callable(getattr(model, "fast_path", None)):
            try:
                fast = model.fast_path()
            except (ValueError, TypeError, NotImplementedError):
                fast = None
        self._fast = fast

    def __repr__(self) -> str:
        return f"InputNoise({self.model!r}, noise_std={self.noise_std!r})"

    def predict_next(self, history) -> np.ndarray:
        """Prediction for the noisy input vector of ``history`` (memory, n_dims)."""
        h = np.asarray(history, dtype=float)
        noise = self._rng.normal(0.0, self.noise_std, h.size)  # x_in order, newest first
        if self._fast is not None:
            return np.array(self._fast.predict(delay_vector(h) + noise))
        noisy = h + noise.reshape(self.memory, self.n_dims_)[::-1]
        return np.asarray(self.model.predict_next(noisy), dtype=float)


class SensorNoise(InputNoise):
    """A model whose *measurements* get Gaussian white noise once, kept in the delay line.

    Each new measurement (the newest row of the history) gets n ~ N(0, noise_std^2 I) once;
    the noisy value then moves down the delay window unchanged, as a noisy sensor's reading
    would (the first call noises the whole start window). One wrapper per reproduction.
    With the same seed every wrapped model sees the same noise.
    """

    def __init__(self, model: Any, noise_std: float, random_state: Any = None) -> None:
        super().__init__(model, noise_std, random_state)
        self._window: np.ndarray | None = None

    def predict_next(self, history) -> np.ndarray:
        """Prediction for the window of noisy measurements ending at ``history[-1]``."""
        h = np.asarray(history, dtype=float)
        if self._window is None:
            self._window = h + self._rng.normal(0.0, self.noise_std, h.shape)
        else:
            new = h[-1] + self._rng.normal(0.0, self.noise_std, h.shape[1])
            self._window = np.vstack([self._window[1:], new[None, :]])
        if self._fast is not None:
            return np.array(self._fast.predict(delay_vector(self._window)))
        return np.asarray(self.model.predict_next(self._window), dtype=float)
