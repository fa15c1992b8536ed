r"""Time scaling of the simulated plants' motions, and the torque limits they are scaled to.

A plant that plans its own motion to each setpoint (the dynamic and MuJoCo plants' quintics,
the kinematic plant's implied straight line) can stretch it in time when the supervisor's
``speed_policy="scale"`` asks (``plant.limit_speed``): the quintic's peak speed is
:math:`15/8\,|\Delta q_j| / T`, so T grows until it is 90 % of every joint's limit, and on
the dynamic plant until the nominal model's inverse dynamics along it stay within 90 % of the
torque limits (:func:`stretched_ticks`); :func:`vqtam.robot.plants.torque_limits.
resolve_torque_limits` gives those limits (re-exported here, its home before).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .torque_limits import resolve_torque_limits

__all__ = ["resolve_torque_limits", "stretched_ticks"]


def stretched_ticks(plant: Any, q_from, q_to, n_move: int, qd_max) -> int:
    r"""Ticks of a quintic from q_from to q_to that keep it within the limits.

    The move's duration T grows until its peak speed :math:`15/8 |\Delta q_j| / T` is at most
    90 % of ``qd_max`` on every joint (the servo's overshoot stays below the limit) and the
    nominal model's inverse dynamics at 16 points along it stay within 90 % of the torque
    limits (T grows by 25 % at a time, at most 12 times; gravity alone above a limit cannot be
    helped by time and is left to the saturation count).
    """
    dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
    T = max(n_move * plant.dt, 1.875 * float(np.max(dq / (0.9 * np.asarray(qd_max)))))
    lim = plant.torque_limits
    if lim is not None and np.any(dq > 0):
        s = np.linspace(0.0, 1.0, 16)
        for _ in range(12):
            u = s[:, None]
            d = (np.asarray(q_to) - np.asarray(q_from))[None, :]
            q = np.asarray(q_from) + d * (10 * u**3 - 15 * u**4 + 6 * u**5)
            qd = d * (30 * u**2 - 60 * u**3 + 30 * u**4) / T
            qdd = d * (60 * u - 180 * u**2 + 120 * u**3) / T**2
            tau = np.array([plant._nominal_id.tau(q[i], qd[i], qdd[i]) for i in range(len(s))])
            if np.all(np.abs(tau) <= 0.9 * lim):
                break
            T *= 1.25
    return max(n_move, int(np.ceil(T / plant.dt - 1e-9)))
