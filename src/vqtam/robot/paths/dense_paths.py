"""Dense figure-eights for :func:`vqtam.robot.reproduce_dense`: paths at the control rate.

:func:`dense_eight` samples an eight at ``dt`` with a whole number of via periods,
:func:`peak_joint_speed` measures a path and :func:`min_segment_time` finds the fastest eight
within the joints' speed limits.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import check_int, check_real

__all__ = ["dense_eight", "min_segment_time", "peak_joint_speed"]


def dense_eight(
    eight: Any,
    dt: float = 1e-3,
    segment_time: float = 0.05,
    method: str = "jtraj",
    tacc: float | None = None,
    multiple_of: int = 1,
) -> np.ndarray:
    """A figure-eight at the control rate whose period is a whole number of via periods.

    :meth:`Eight.dense` with ``"mstraj"`` does not give exactly 8 x ``segment_time`` / ``dt``
    samples (the toolbox rounds its blends); both methods start and end at rest at the
    crossing, so the path is padded there, at rest, until its number of transitions is a
    multiple of ``multiple_of`` (a dwell of fewer than ``multiple_of`` ticks). Every
    ``multiple_of``-th sample is then a via point, and the via points close the eight too.

    Parameters
    ----------
    eight : Eight
    dt, segment_time : float
        Seconds, as in :meth:`Eight.dense`.
    method : {"jtraj", "mstraj"}
    tacc : float, optional
        Blend time of ``"mstraj"``, seconds; default 0.2 x ``segment_time``.
    multiple_of : int, default=1

    Returns
    -------
    ndarray, shape (n + 1, 6)
        Radians, closed (row n equals row 0), n a multiple of ``multiple_of``.
    """
    multiple_of = check_int(multiple_of, "multiple_of", minimum=1)
    segment_time = check_real(segment_time, "segment_time", low=0.0, low_open=True)
    tacc = 0.2 * segment_time if tacc is None else tacc
    q = np.asarray(eight.dense(dt, segment_time, method=method, tacc=tacc), dtype=float)
    pad = (-(len(q) - 1)) % multiple_of
    if pad:
        q = np.vstack([q, np.repeat(q[-1:], pad, axis=0)])
    return q


def peak_joint_speed(path: np.ndarray, dt: float) -> np.ndarray:
    """Largest |dq/dt| of each joint along a path sampled every ``dt`` s: (n_joints,), rad/s."""
    path = np.asarray(path, dtype=float)
    return np.abs(np.diff(path, axis=0)).max(axis=0) / dt


def min_segment_time(
    eight: Any,
    max_joint_speed,
    dt: float = 1e-3,
    method: str = "jtraj",
    resolution: float = 0.01,
) -> float:
    """The shortest ``segment_time`` at which :func:`dense_eight` keeps every joint speed limit.

    Parameters
    ----------
    eight : Eight
    max_joint_speed : float or array_like, shape (n_joints,)
        Joint speed limits, rad/s (e.g. :data:`vqtam.robot.safety.supervisor.PUMA560_JOINT_SPEED`).
    dt : float, default=1e-3
        Sample time, seconds.
    method : {"jtraj", "mstraj"}
    resolution : float, default=0.01
        The answer is a multiple of this many seconds.

    Returns
    -------
    float
        Seconds per segment between consecutive states of the eight.
    """
    limit = np.asarray(max_joint_speed, dtype=float)
    # a quintic's peak speed scales as 1 / T: start from T = 1 s and scale
    at_one = peak_joint_speed(dense_eight(eight, dt, 1.0, method), dt)
    t = max(resolution, np.ceil(np.max(at_one / limit) / resolution) * resolution)
    while np.any(peak_joint_speed(dense_eight(eight, dt, t, method), dt) > limit):
        t += resolution
    return float(round(t / resolution) * resolution)
