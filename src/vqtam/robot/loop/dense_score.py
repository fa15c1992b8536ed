"""Scores of a control-rate reproduction against the desired dense path (issue 5, item 3).

:func:`score_dense` answers three questions about a :class:`~vqtam.robot.ReproductionLog` of
:func:`vqtam.robot.loop.dense.reproduce_dense`: how far the measured joints were from the desired
1 kHz path (eq. 14 at the best constant delay, and the largest joint error), how much that
delay was, and whether the arm went all the way round the eight in the eight's order
(:func:`states_in_order` on where the desired path passes its via states, :func:`passages`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._validation import check_array, check_int, check_real
from ..files.log import ReproductionLog

__all__ = ["DenseScore", "passages", "score_dense", "states_in_order"]


@dataclass(frozen=True)
class DenseScore:
    """How well a control-rate reproduction followed the desired dense path.

    Attributes
    ----------
    nrmse : float
        Eq. 14 (RMS over joints and ticks) of the measured joints against the desired path
        delayed by ``delay``, radians.
    delay : float
        The constant delay of the measured path behind the desired one that minimises the
        NRMSE, seconds (negative: ahead), searched in whole ticks.
    max_deviation : float
        Largest |measured - desired| over joints and ticks at that delay, radians.
    nrmse_undelayed : float
        Eq. 14 without the delay, radians.
    states_in_order : int
        Via states of the eight reached one after the other in the eight's order, from the
        start (see :func:`states_in_order`).
    n_states : int
        Via states in one period (8 for an eight).
    """

    nrmse: float
    delay: float
    max_deviation: float
    nrmse_undelayed: float
    states_in_order: int
    n_states: int

    @property
    def went_round(self) -> bool:
        """True when the measured path went all the way round at least once, in order."""
        return self.states_in_order >= self.n_states


def states_in_order(path, states, tol: float = float(np.deg2rad(3.0)), targets=None) -> int:
    """How many via states a path reaches in the order of the trajectory.

    The path's visits are the runs of rows within ``tol`` of a via state (identical via
    states, such as the eight's crossing, count as one). Starting from the via state the path
    starts at, the visits must follow the order ``states[1], states[2], ...`` (wrapping round);
    the count stops at the first visit out of order, e.g. entering the wrong lobe at the
    crossing, or turning back.

    Parameters
    ----------
    path : array_like, shape (n_ticks, n_dims)
        Joint angles including the start, radians.
    states : array_like, shape (n_states, n_dims)
        The via states of one period in order (the eight's :attr:`Eight.cycle`); the path
        starts at ``states[0]``.
    tol : float, default=3 deg (in radians)
    targets : array_like, shape (n_states, n_dims), optional
        Where the path should pass each state, when not through it (e.g. :func:`passages`
        of a blended path); distances are taken to these, identity (the crossing) from
        ``states``. Default ``states``.

    Returns
    -------
    int
        States reached in order; ``>= n_states`` means at least one full period.
    """
    p = check_array(path, "path", ndim=2)
    s = check_array(states, "states", ndim=2, n_cols=p.shape[1], min_rows=2)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    t = s if targets is None else check_array(targets, "targets", ndim=2, n_cols=p.shape[1])
    if t.shape != s.shape:
        raise ValueError(
            f"targets must have the shape of states {s.shape}, got an array of shape {t.shape}"
        )
    return _count_in_order(p, t, _labels(s), tol)


def _labels(states: np.ndarray) -> np.ndarray:
    """Label of each via state: the index of the first identical one (the crossing's 0)."""
    m = len(states)
    return np.array(
        [min(j for j in range(m) if np.allclose(states[j], states[i])) for i in range(m)]
    )


def _count_in_order(path: np.ndarray, targets: np.ndarray, label: np.ndarray, tol: float) -> int:
    m = len(targets)
    d = np.linalg.norm(path[:, None, :] - targets[None, :, :], axis=2)
    near = d.argmin(axis=1)
    visits = [int(label[j]) for j, ok in zip(near, d.min(axis=1) <= tol, strict=True) if ok]
    runs = [v for i, v in enumerate(visits) if i == 0 or v != visits[i - 1]]
    if runs and runs[0] == label[0]:
        runs = runs[1:]
    count = 0
    for v in runs:
        if v != label[(count + 1) % m]:
            break
        count += 1
    return count


def passages(desired, states) -> np.ndarray:
    """Where a dense path passes its via states: the sample nearest each one, in its window.

    Via state j of ``n_states`` is due at sample j n / n_states of the period n; the sample of
    ``desired`` nearest to it within half a segment of that time is where the path passes it.
    For ``jtraj`` paths that is the via state itself; a blended (``mstraj``) path cuts the
    corners, and a reproduction is judged by where the desired path goes, not by the corners
    it cuts.

    Parameters
    ----------
    desired : array_like, shape (n + 1, n_dims)
        Closed dense path, radians.
    states : array_like, shape (n_states, n_dims)
        Via states of one period in order, radians.

    Returns
    -------
    ndarray, shape (n_states, n_dims)
    """
    q = check_array(desired, "desired", ndim=2, min_rows=2)
    s = check_array(states, "states", ndim=2, n_cols=q.shape[1], min_rows=1)
    n, m = len(q) - 1, len(s)
    out = np.empty_like(s)
    half = max(1, n // (2 * m))
    for j in range(m):
        idx = (round(j * n / m) + np.arange(-half, half + 1)) % n
        out[j] = q[idx[np.argmin(np.linalg.norm(q[idx] - s[j], axis=1))]]
    return out


def score_dense(
    log: ReproductionLog,
    desired,
    states,
    *,
    start: int = 0,
    max_delay: float = 0.1,
    tol: float = float(np.deg2rad(3.0)),
) -> DenseScore:
    """Score a control-rate reproduction against the desired dense path.

    Tick k of the log (its end, (k + 1) dt after the start) is compared with sample
    ``start + k + 1`` of the desired path (wrapping round the period) shifted by the constant
    delay in [-``max_delay``, ``max_delay``] that minimises eq. 14 (the lag of the controller
    and any lead or lag of the model; a model that runs at the wrong speed is not forgiven
    by a constant delay). A log that stopped early is scored on the ticks it has.

    Parameters
    ----------
    log : ReproductionLog
        From :func:`reproduce_dense` (``meta["dt"]`` gives the tick).
    desired : array_like, shape (n + 1, n_joints)
        The closed dense path (row n equals row 0), radians, at the log's tick.
    states : array_like, shape (n_states, n_joints)
        Via states of one period; where the desired path passes them (:func:`passages`) is
        what :func:`states_in_order` counts.
    start : int, default=0
        Sample of ``desired`` the run started at.
    max_delay : float, default=0.1
        Seconds.
    tol : float, default=3 deg (in radians)

    Returns
    -------
    DenseScore
    """
    q = check_array(desired, "desired", ndim=2, min_rows=2)
    period = len(q) - 1
    dt = float(log.meta.get("dt", 1e-3))
    start = check_int(start, "start", minimum=0)
    max_delay = check_real(max_delay, "max_delay", low=0.0)
    meas = log.measured
    n = len(meas)
    if n == 0:
        nan = float("nan")
        return DenseScore(nan, nan, nan, nan, 0, len(states))
    want = q[(start + 1 + np.arange(n)) % period]
    best = None
    lmax = min(round(max_delay / dt), n - 1)
    for lag in range(-lmax, lmax + 1):
        a = meas[max(lag, 0) : n + min(lag, 0)]
        b = want[max(-lag, 0) : n - max(lag, 0)]
        err = float(np.sqrt(np.mean((a - b) ** 2)))
        if best is None or err < best[1]:
            best = (lag, err, float(np.abs(a - b).max()))
    undelayed = float(np.sqrt(np.mean((meas - want) ** 2)))
    path = log.trajectory(include_start=True)
    reached = states_in_order(path, states, tol, targets=passages(q, states))
    return DenseScore(best[1], best[0] * dt, best[2], undelayed, reached, len(states))
