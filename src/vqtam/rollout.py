"""The free-running loop shared by every model: a tapped delay line fed with its own output.

:func:`rollout_delay_line` is the reproduction of the paper's Fig. 2 without a robot: the
model predicts theta_hat(t + 1) from the delay vector (eq. 12), the prediction becomes the
newest state, the oldest drops out. With ``noise_std > 0`` Gaussian white noise is added to the
states of the input vector at every step (the paper's noise test, Fig. 4b) and the clean
prediction is what is fed back. The noise is drawn as one ``normal(0, noise_std,
size=(n_steps, memory * n_dims))`` block from the Generator, so that one seed gives every model
(:class:`vqtam.TrajectoryModel` and the baselines) the same noise: comparisons are paired.

:func:`check_history` is the one validation of a ``(memory, n_dims)`` history they all use.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ._validation import _sk_array, as_generator, check_array, check_int, check_real

__all__ = ["check_histories", "check_history", "rollout_delay_line", "rollout_pipeline"]


def check_history(
    history, memory: int, n_dims: int, name: str = "history", lag: int = 1
) -> np.ndarray:
    """A finite float64 history of shape (memory, n_dims), oldest row first.

    ``memory`` is the number of rows; with spaced taps (``lag`` > 1) pass the window's length
    in states, (taps - 1) lag + 1, and the message says so. A 1-D history is accepted for one
    row.
    """
    h = check_array(history, name, ndim=(1, 2))
    if h.ndim == 1 and memory == 1:
        h = h[None, :]
    if h.shape != (memory, n_dims):
        rows = "memory" if lag == 1 else f"(memory - 1) * lag + 1 with lag={lag}"
        raise ValueError(
            f"{name} must have shape ({rows}, n_dims) = ({memory}, {n_dims}), oldest row "
            f"first; got an array of shape {h.shape}"
        )
    return h


def check_histories(X, rows: int, n_dims: int, owner: str = "the model") -> np.ndarray:
    """Histories (n, rows, n_dims) from ``predict``'s X: 3-D histories, or 2-D states held.

    A 2-D X (n, n_dims) is checked as scikit-learn checks X (its phrases, and "X has k
    features, but ``owner`` is expecting n_dims features as input") and each state is
    repeated ``rows`` times: the history of an arm held still there.
    """
    if np.ndim(X) == 3:
        h = check_array(X, "X", ndim=3)
        if h.shape[1:] != (rows, n_dims):
            raise ValueError(
                f"histories must have shape (n, {rows}, {n_dims}), oldest row first; got {h.shape}"
            )
        return h
    states = _sk_array(X, "X")
    if states.shape[1] != n_dims:
        raise ValueError(
            f"X has {states.shape[1]} features, but {owner} is expecting {n_dims} features "
            "as input."
        )
    return np.repeat(states[:, None, :], rows, axis=1)


def rollout_pipeline(pipeline: Any, initial_history, n_steps: int, **kwargs: Any) -> np.ndarray:
    """A rollout of a scikit-learn ``Pipeline`` ending in a trajectory model, in its input units.

    The steps before the model (a ``StandardScaler``, ...) transform the start, the model
    (``pipeline[-1]``) rolls out in its own units, and the path is brought back through the
    steps' ``inverse_transform`` in reverse order: the result is in the units of the data the
    pipeline was fitted on.

    Parameters
    ----------
    pipeline : sklearn.pipeline.Pipeline
        Fitted; every step before the last has ``transform`` and ``inverse_transform``.
    initial_history : array_like, shape (n_history_, n_dims)
        The start, oldest row first, in the pipeline's input units.
    n_steps : int
    **kwargs
        Passed to the model's ``rollout`` (``noise_std`` is in the model's units).

    Returns
    -------
    ndarray, shape (n_steps, n_dims)
    """
    head = pipeline[:-1]
    start = head.transform(check_array(initial_history, "initial_history"))
    path = pipeline[-1].rollout(start, n_steps, **kwargs)
    return head.inverse_transform(path)


def rollout_delay_line(
    predict_vector: Callable[[np.ndarray], np.ndarray],
    x_in: np.ndarray,
    n_dims: int,
    n_steps: int,
    noise_std: float = 0.0,
    random_state: Any = None,
    n_delay: int | None = None,
    lag: int = 1,
    line: np.ndarray | None = None,
) -> np.ndarray:
    """Free-running reproduction through a tapped delay line (Fig. 2), with input noise (Fig. 4b).

    Parameters
    ----------
    predict_vector : callable
        ``predict_vector(x) -> ndarray (n_dims,)`` for one input vector x; must not modify x.
    x_in : ndarray, shape (d_in,)
        The initial input vector: the delay vector [theta(t), ..., theta(t - n + 1)] (eq. 12),
        newest state first, possibly followed by constant features (a context label).
    n_dims : int
        Size of one state.
    n_steps : int
        Number of states to generate.
    noise_std : float, default=0.0
        Standard deviation of the noise added to every state component of the input vector at
        every step, in the units of the states.
    random_state : None, int or numpy.random.Generator
        Seed of the noise (only used when ``noise_std > 0``).
    n_delay : int, optional
        Length of the delay-line part of ``x_in`` (default: all of it); the rest is constant.
    lag : int, default=1
        Spacing of the taps (see :func:`vqtam.delay_embed`). With lag > 1 the taps are every
        lag-th state of ``line``, the whole window of past states, moved on one state per step.
    line : ndarray, shape ((n_delay / n_dims - 1) lag + 1, n_dims), optional
        The initial window, oldest row first; needed when lag > 1.

    Returns
    -------
    ndarray, shape (n_steps, n_dims)
        theta_hat(t + 1), ..., theta_hat(t + n_steps).
    """
    n_steps = check_int(n_steps, "n_steps", minimum=0)
    noise_std = check_real(noise_std, "noise_std", low=0.0)
    x = np.array(x_in, dtype=np.float64)
    L = x.size if n_delay is None else int(n_delay)
    noise = None
    if noise_std > 0.0:
        noise = np.zeros((n_steps, x.size))
        noise[:, :L] = as_generator(random_state).normal(0.0, noise_std, size=(n_steps, L))
    out = np.empty((n_steps, n_dims))
    if lag > 1:
        window = np.array(line, dtype=np.float64)[::-1].copy()  # newest state first
        for t in range(n_steps):
            x[:L] = window[::lag].ravel()
            out[t] = predict_vector(x if noise is None else x + noise[t])
            window[1:] = window[:-1].copy()
            window[0] = out[t]
        return out
    for t in range(n_steps):
        out[t] = predict_vector(x if noise is None else x + noise[t])
        x[n_dims:L] = x[: L - n_dims].copy()  # the tapped delay line moves on (eq. 12)
        x[:n_dims] = out[t]
    return out
