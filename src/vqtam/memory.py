r"""Short-term memory: the tapped delay line that turns sequences into VQTAM training pairs.

For a trajectory theta(t) of shape (n_steps, n_dims) and memory order n (eq. 12),

.. math::

    \mathbf{x}^{in}(t) = [\boldsymbol\theta(t), \boldsymbol\theta(t-1), \dots,
                          \boldsymbol\theta(t-n+1)]^T, \qquad
    \mathbf{x}^{out}(t) = \boldsymbol\theta(t+1),

newest state first. With exogenous inputs u(t) this is the NARX form of eqs. 4 and 9,
x_in(t) = [y(t), ..., y(t - n_y + 1); u(t), ..., u(t - n_u + 1)] and x_out(t) = y(t + 1).

**Spaced taps (the embedding delay).** With a lag tau > 1 the taps are spaced in time,

.. math:: \mathbf{x}^{in}(t) = [\boldsymbol\theta(t), \boldsymbol\theta(t-\tau), \dots,
          \boldsymbol\theta(t-(n-1)\tau)]^T,

the delay embedding of Takens and of Packard et al.: the window then spans (n - 1) tau + 1
states (:func:`history_length`). On a densely sampled trajectory that crosses itself, the two
branches' consecutive windows at the crossing differ by less than one sampling step; spaced
taps make them differ by tau steps. :func:`choose_lag` picks tau from the data; tau = 1 is the
paper's delay line.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._validation import check_array, check_int, check_real, describe

__all__ = [
    "CLOSURE_ATOL",
    "as_sequences",
    "choose_lag",
    "delay_embed",
    "delay_vector",
    "drop_closure",
    "history_length",
    "hold_goal",
    "prepare_sequences",
    "start_histories",
]

#: Default tolerance of the closing-repeat test of cyclic trajectories, units of the states.
CLOSURE_ATOL = 1e-9


def as_sequences(data, name: str) -> list[np.ndarray]:
    """One (n_steps, n_dims) array or a list of them -> list of finite float64 2-D arrays.

    All sequences must have the same number of columns; a 1-D array is one sequence of
    scalars.
    """
    if isinstance(data, (str, bytes)):
        raise TypeError(f"{name} must be an array of numbers or a list of arrays, got {data!r}")
    if isinstance(data, np.ndarray) or not isinstance(data, Sequence):
        arr = check_array(data, name, ndim=(1, 2))
        seqs = [arr[:, None] if arr.ndim == 1 else arr]
    else:
        if len(data) == 0:
            raise ValueError(f"{name} must hold at least one sequence, got an empty list")
        # A list of numbers is one 1-D sequence; a list of arrays is several sequences.
        first = np.asarray(data[0]) if not isinstance(data[0], (str, bytes)) else None
        if first is not None and first.ndim == 0:
            arr = check_array(data, name, ndim=1)
            seqs = [arr[:, None]]
        else:
            seqs = []
            for i, s in enumerate(data):
                arr = check_array(s, f"{name}[{i}]", ndim=(1, 2))
                seqs.append(arr[:, None] if arr.ndim == 1 else arr)
    n_dims = seqs[0].shape[1]
    for i, s in enumerate(seqs):
        if s.shape[1] != n_dims:
            raise ValueError(
                f"{name}[{i}] has {s.shape[1]} columns but {name}[0] has {n_dims}; "
                "every sequence must have the same number of dimensions"
            )
    return seqs


def drop_closure(seq: np.ndarray, atol: float = CLOSURE_ATOL) -> np.ndarray:
    """Drop the last state of a closed sequence when it repeats the first (within ``atol``)."""
    if len(seq) > 1 and np.allclose(seq[0], seq[-1], rtol=0.0, atol=atol):
        return seq[:-1]
    return seq


def history_length(memory: int, lag: int = 1) -> int:
    """States a window of ``memory`` taps spaced ``lag`` apart spans: (memory - 1) lag + 1."""
    return (int(memory) - 1) * int(lag) + 1


#: Goal windows :func:`hold_goal` teaches per open sequence, in windows' lengths: enough
#: copies of the final state that the all-goal window is learned, and learned by more than
#: one training pair so that the map gives it a neuron of its own.
GOAL_WINDOWS = 2


def hold_goal(sequences: list[np.ndarray], n_history: int) -> list[np.ndarray]:
    r"""Open sequences with their final state held: the goal becomes a fixed point.

    An open trajectory ends at a goal theta(N); without more, no training pair says what
    follows it, so a free-running delay line leaves the goal on whatever the nearest
    prototype predicts. Repeating theta(N) ``GOAL_WINDOWS * n_history`` times teaches the
    windows that end at the goal, down to the window made of the goal alone,

    .. math:: [\boldsymbol\theta(N), \dots, \boldsymbol\theta(N)] \mapsto
              \boldsymbol\theta(N),

    so that the learned map (eq. 13) has a fixed point there: the closed loop arrives and
    stays, as a time-indexed primitive reaches its goal and holds it.

    Parameters
    ----------
    sequences : list of ndarray, shape (n_states, n_dims)
    n_history : int
        States in a window, (memory - 1) lag + 1 (:func:`history_length`).

    Returns
    -------
    list of ndarray, shape (n_states + GOAL_WINDOWS * n_history, n_dims)
    """
    n = GOAL_WINDOWS * int(n_history)
    return [np.vstack([s, np.repeat(s[-1:], n, axis=0)]) for s in sequences]


def delay_vector(history: np.ndarray, lag: int = 1) -> np.ndarray:
    """x_in of eq. 12 from a history, oldest row first -> (memory * n_dims,).

    ``history`` has shape ((memory - 1) lag + 1, n_dims); the taps are its newest row and every
    ``lag``-th row before it (all rows for lag 1).
    """
    return np.ascontiguousarray(history[::-1][:: int(lag)]).ravel()


def delay_embed(
    y,
    memory: int = 2,
    *,
    u=None,
    input_memory: int | None = None,
    cyclic: bool = False,
    closure_atol: float = CLOSURE_ATOL,
    return_index: bool = False,
    lag: int = 1,
):
    """Training pairs of the tapped delay line (eq. 12; NARX form of eqs. 4 and 9).

    Parameters
    ----------
    y : array_like, shape (n_steps, n_dims), or list of such arrays
        The sequence(s) to predict, time running down the rows, oldest first. Several
        sequences are embedded separately: no window crosses a sequence boundary.
    memory : int, default=2
        n_y (n_theta in eq. 12): past outputs in x_in. May be 0 only with exogenous inputs.
    u : array_like, shape (n_steps, n_u), or list of such arrays, optional
        Exogenous inputs aligned with ``y`` (same number of rows per sequence).
    input_memory : int, optional
        n_u: past inputs in x_in (default ``memory``, at least 1).
    cyclic : bool, default=False
        Treat each sequence as closed: windows wrap around the end. If the last state repeats
        the first (within ``closure_atol``), that repeat is dropped first, so that it does not
        become a transition of its own.
    closure_atol : float, default=1e-9
        Tolerance of the closure test, in the units of ``y``.
    return_index : bool, default=False
        Also return, for every pair, its sequence number and the time t of x_in(t).
    lag : int >= 1, default=1
        tau, the spacing of the taps in time steps (the embedding delay): x_in(t) =
        [y(t), y(t - tau), ..., y(t - (n_y - 1) tau), u(t), ..., u(t - (n_u - 1) tau)].
        1 is the paper's consecutive delay line.

    Returns
    -------
    x_in : ndarray, shape (n_pairs, memory * n_dims + input_memory * n_u)
        [y(t), ..., y(t - n_y + 1), u(t), ..., u(t - n_u + 1)].
    x_out : ndarray, shape (n_pairs, n_dims)
        y(t + 1).
    seq, t : ndarray of int64, shape (n_pairs,)
        Only with ``return_index``.

    Notes
    -----
    A non-cyclic sequence of N states gives N - (max(n_y, n_u) - 1) tau - 1 pairs; a cyclic one
    of N distinct states gives N pairs. The window must be shorter than every sequence.

    Examples
    --------
    >>> x_in, x_out = delay_embed(np.arange(5.0)[:, None], memory=2)
    >>> x_in.tolist(), x_out.ravel().tolist()
    ([[1.0, 0.0], [2.0, 1.0], [3.0, 2.0]], [2.0, 3.0, 4.0])
    """
    ys = as_sequences(y, "y")
    min_memory = 0 if u is not None else 1
    memory = check_int(memory, "memory", minimum=min_memory)
    closure_atol = check_real(closure_atol, "closure_atol", low=0.0)
    if u is not None:
        us = as_sequences(u, "u")
        if len(us) != len(ys):
            raise ValueError(f"u holds {len(us)} sequences but y holds {len(ys)}")
        for i, (a, b) in enumerate(zip(ys, us, strict=True)):
            if len(a) != len(b):
                raise ValueError(
                    f"u[{i}] has {len(b)} rows but y[{i}] has {len(a)}; they must be aligned"
                )
        input_memory = check_int(
            memory if input_memory is None else input_memory, "input_memory", minimum=1
        )
    else:
        us = None
        if input_memory is not None:
            raise ValueError("input_memory is given but there are no exogenous inputs u")
        input_memory = 0
    lag = check_int(lag, "lag", minimum=1)
    tau = lag
    lag = history_length(max(memory, input_memory), tau)
    xs_in, xs_out, seq_ids, times = [], [], [], []
    for i, seq in enumerate(ys):
        useq = us[i] if us is not None else None
        if cyclic:
            closed = drop_closure(seq, closure_atol)
            if useq is not None:
                useq = useq[: len(closed)]
            seq = closed
        n = len(seq)
        if lag >= n:
            what = "distinct states" if cyclic else "states"
            window = f"memory={memory}" + (
                f", input_memory={input_memory}" if us is not None else ""
            )
            if tau > 1:
                window += f" with lag={tau} (a window of {lag} states)"
            raise ValueError(
                f"memory must be smaller than the length of every sequence: {window}"
                f" but y[{i}] has {n} {what}"
            )
        t = np.arange(n) if cyclic else np.arange(lag - 1, n - 1)
        parts = [seq[(t - j * tau) % n] for j in range(memory)]
        if useq is not None:
            parts += [useq[(t - j * tau) % n] for j in range(input_memory)]
        xs_in.append(np.hstack(parts) if parts else np.empty((len(t), 0)))
        xs_out.append(seq[(t + 1) % n])
        seq_ids.append(np.full(len(t), i, dtype=np.int64))
        times.append(t.astype(np.int64))
    x_in = np.ascontiguousarray(np.vstack(xs_in))
    x_out = np.ascontiguousarray(np.vstack(xs_out))
    if return_index:
        return x_in, x_out, np.concatenate(seq_ids), np.concatenate(times)
    return x_in, x_out


#: Windows closer than this many steps in time are neighbours on one branch in
#: :func:`choose_lag`, not two branches (about the stretch KSOM's default 12 prototypes cover on
#: a map of 2 to 3 neurons per state).
LAG_REACH = 3

#: Two branches are told apart when their windows are at least this fraction of the
#: trajectory's extent apart (5 %: 3 deg on a 60 deg eight; the paper's 8-state eights pass
#: with consecutive taps, 200-state eights need taps about 4 steps apart).
LAG_SEPARATION = 0.05

#: Most windows :func:`choose_lag` compares per candidate lag (longer sequences are thinned).
_LAG_MAX_PAIRS = 3000


def choose_lag(trajectories, memory: int, cyclic: bool = False, max_lag: int | None = None) -> int:
    r"""The smallest tap spacing tau whose windows tell a crossing's branches apart.

    For each candidate tau = 1, 2, ... the delay vectors x_in(t) (eq. 12 with spaced taps) of
    each sequence are compared with each other: windows of the same sequence that are far apart
    in time (more than the window's span plus 2 :data:`LAG_REACH` steps), such as the two
    branches of a crossing or the return of a path near where it has been, must be at least
    :data:`LAG_SEPARATION` times the sequence's extent (the norm of its range) apart. tau is
    the first that passes; tau = 1 (the paper's consecutive taps) whenever that already holds,
    as on sparsely sampled trajectories, where the branches' windows differ by a whole, large
    step. When no tau up to ``max_lag`` passes (a path that dwells, or retraces itself
    exactly) the taps stay consecutive.

    Parameters
    ----------
    trajectories : array_like, shape (n_states, n_dims), or list of such arrays
    memory : int >= 1
        Taps of the delay line; memory 1 has nothing to space (returns 1).
    cyclic : bool, default=False
    max_lag : int, optional
        Largest tau tried (default: the largest whose window spans at most a quarter of the
        shortest sequence).

    Returns
    -------
    int
        tau >= 1.
    """
    memory = check_int(memory, "memory", minimum=1)
    seqs = as_sequences(trajectories, "trajectories")
    if cyclic:
        seqs = [drop_closure(s) for s in seqs]
    shortest = min(len(s) for s in seqs)
    if max_lag is None:
        max_lag = max(1, (shortest // 4 - 1) // max(1, memory - 1))
    max_lag = check_int(max_lag, "max_lag", minimum=1)
    if memory == 1:
        return 1
    for tau in range(1, max_lag + 1):
        if history_length(memory, tau) >= shortest:
            break
        if _separates(seqs, memory, tau, cyclic):
            return tau
    return 1


def _separates(seqs: list[np.ndarray], memory: int, tau: int, cyclic: bool) -> bool:
    """Whether windows far apart in time are far apart in space (see :func:`choose_lag`)."""
    gap = history_length(memory, tau) + 2 * LAG_REACH
    for seq in seqs:
        X, _, _, t = delay_embed(seq, memory, cyclic=cyclic, lag=tau, return_index=True)
        need = LAG_SEPARATION * float(np.linalg.norm(np.ptp(seq, axis=0)))
        step = max(1, -(-len(X) // _LAG_MAX_PAIRS))
        idx = np.arange(0, len(X), step)
        Xs, ts = X[idx], t[idx]
        for start in range(0, len(idx), 256):
            block = Xs[start : start + 256]
            d2 = ((block[:, None, :] - Xs[None, :, :]) ** 2).sum(axis=2)
            dt = np.abs(ts[start : start + 256, None] - ts[None, :])
            if cyclic:
                dt = np.minimum(dt, len(seq) - dt)
            far = dt > gap
            if np.any(far) and float(np.sqrt(d2[far].min())) < need:
                return False
    return True


def start_histories(sequences: list[np.ndarray], memory: int, cyclic: bool) -> list[np.ndarray]:
    """The first window of each sequence, shape (memory, n_dims), oldest row first.

    Non-cyclic: rows 0 .. memory - 1, so a rollout continues with state ``memory``. Cyclic: the
    window that ends at state 0 (wrapping round), so a rollout continues with state 1, as when
    the operator places the robot at the start of a closed trajectory. With spaced taps pass
    the window's length in states (:func:`vqtam.memory.history_length`) as ``memory``.
    """
    out = []
    for seq in sequences:
        if cyclic:
            seq = drop_closure(seq)
            idx = (np.arange(-memory + 1, 1)) % len(seq)
            out.append(seq[idx].copy())
        else:
            out.append(seq[:memory].copy())
    return out


def prepare_sequences(trajectories, memory: Any, cyclic: Any, lag: int = 1):
    """Validate the arguments of ``fit`` and split the training data into sequences.

    Returns
    -------
    memory : int
    cyclic : bool
    sequences : list of ndarray, shape (n_states, n_dims)
        As given (a closing repeat still in place; :func:`vqtam.delay_embed` drops it itself).
    training_sequences : list of ndarray
        Closing repeats removed when cyclic: the states that are learned.
    start_histories : list of ndarray, shape ((memory - 1) lag + 1, n_dims)
        From :func:`start_histories`.
    """
    memory = check_int(memory, "memory", minimum=1)
    if not isinstance(cyclic, (bool, np.bool_)):
        raise TypeError(f"cyclic must be True or False, got {describe(cyclic)}")
    cyclic = bool(cyclic)
    seqs = as_sequences(trajectories, "trajectories")
    training = [drop_closure(s) if cyclic else s for s in seqs]
    span = history_length(memory, lag)
    for i, seq in enumerate(training):
        if span >= len(seq):
            what = "distinct states" if cyclic else "states"
            window = f"memory={memory}" + (f" with lag={lag} ({span} states)" if lag > 1 else "")
            count = f"{len(seq)} {what}" if len(seq) > 1 else f"only 1 sample (one {what[:-1]})"
            raise ValueError(
                f"memory must be smaller than the length of every trajectory: {window} "
                f"but trajectories[{i}] has {count}"
            )
    return memory, cyclic, seqs, training, start_histories(seqs, span, cyclic)
