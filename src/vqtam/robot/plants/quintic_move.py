r"""The commanded mode of the dynamic plant: a quintic from the last setpoint, then a hold.

:meth:`vqtam.robot.plants.dynamic.DynamicArm.command` moves the reference from the previous
setpoint to the new one along the toolbox's quintic ``jtraj``
(:func:`vqtam.robot.paths.quintic.jtraj`, in a fixed order) during ``move_fraction *
settle_time`` and holds it for the rest of ``settle_time``; a speed cap
(:meth:`~vqtam.robot.plants.dynamic.DynamicArm.limit_speed`) stretches the move
(:func:`vqtam.robot.plants.time_scaling.stretched_ticks`) and keeps the hold after it. Its
peak speed is

.. math:: \dot q_{j,\max} = \frac{15}{8} \frac{|\Delta q_j|}{T}, \qquad T = n_{move}\,dt.

The control-rate mode (``track``, one reference sample per tick) takes its reference as given
and needs none of this.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .time_scaling import stretched_ticks

__all__ = ["move_ticks", "peak_speed", "quintic_reference"]


def move_ticks(plant: Any, q_from, q_to) -> tuple[int, int]:
    """(all ticks, moving ticks) of ``plant.command(q_to)`` from ``q_from``.

    ``settle_time / dt`` ticks, the first ``move_fraction`` of them moving; with a speed cap
    (``plant._speed_cap``, rad/s per joint) the move is stretched to the speed and torque
    limits and the hold after it kept.
    """
    n = max(1, round(plant.settle_time / plant.dt))
    n_move = max(1, round(plant.move_fraction * n))
    if plant._speed_cap is not None:  # a longer move, the same hold after it
        longer = stretched_ticks(plant, np.asarray(q_from), np.asarray(q_to), n_move,
                                 plant._speed_cap)  # fmt: skip
        n, n_move = n + longer - n_move, longer
    return n, n_move


def peak_speed(q_from, q_to, n_move: int, dt: float) -> np.ndarray:
    """Peak joint speeds, rad/s (n_joints,), of a quintic of ``n_move`` ticks of ``dt``
    seconds (a one-tick move: a step, |dq| / dt)."""
    dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
    return dq / dt if n_move <= 1 else 1.875 * dq / (n_move * dt)


def quintic_reference(q_from, q_to, n: int, n_move: int, dt: float) -> tuple[np.ndarray, ...]:
    """The reference of every tick: (q_r, qd_r, qdd_r), each (n, n_joints), rad, rad/s, rad/s^2.

    A quintic from ``q_from`` to ``q_to`` over the first ``n_move`` ticks (sampled at the end
    of each), then ``q_to`` at rest; ``n_move <= 1`` is a step to ``q_to``.
    """
    n_joints = len(q_to)
    qr = np.empty((n, n_joints))
    qdr = np.zeros((n, n_joints))
    qddr = np.zeros((n, n_joints))
    if n_move <= 1:
        qr[:] = q_to
    else:
        from ..paths.quintic import jtraj

        # with a time vector jtraj scales by its last value, T = n_move * dt
        traj = jtraj(q_from, q_to, np.arange(1, n_move + 1) * dt)
        qr[:n_move] = traj.q
        qdr[:n_move] = traj.qd
        qddr[:n_move] = traj.qdd
        qr[n_move:] = q_to
    return qr, qdr, qddr
