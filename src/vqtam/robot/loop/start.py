"""The start of a reproduction: the arguments checked, then the arm moved to the start.

Before anything moves, :func:`check_args` checks the model, the plant and the operator's
initial history; :func:`approach_start` then commands the newest state of that history and puts
the measured start in its place (the supervisor checks it like any measurement). The loop
(:func:`vqtam.robot.loop.cycle.run_loop`) takes it from there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._validation import check_array, check_int
from ..plants.plant import Plant
from ..safety.rules import parse_reading
from ..safety.supervisor import Stop, Supervisor
from .watchdog import Watchdog

__all__ = [
    "MAX_START_SETPOINTS",
    "Approach",
    "approach_start",
    "check_args",
    "reading_q",
    "reading_qd",
    "start_path",
    "start_refusal",
]


def check_args(model: Any, plant: Any, initial_history: Any, n_steps: Any) -> tuple:
    """Check the arguments of a reproduction before anything moves.

    Parameters
    ----------
    model : any
        Needs ``memory`` and ``predict_next(history)``; ``n_dims_`` (if it has one) must equal
        the plant's joints.
    plant : Plant
    initial_history : array_like, shape (memory, n_joints), or (n_joints,) with memory 1
        Radians, oldest row first.
    n_steps : int >= 0

    Returns
    -------
    history : ndarray, shape (memory, n_joints)
        A copy of ``initial_history``.
    n_steps : int

    Raises
    ------
    TypeError, ValueError
        Naming the argument and what was expected.
    """
    if not callable(getattr(model, "predict_next", None)) or not hasattr(model, "memory"):
        raise TypeError(
            f"model must have `memory` and `predict_next(history)` (a fitted TrajectoryModel "
            f"or baseline), got {type(model).__name__}"
        )
    if not isinstance(plant, Plant):
        raise TypeError(f"plant must be a vqtam.robot.Plant, got {type(plant).__name__}")
    # states in a history: memory, or (memory - 1) lag + 1 with spaced taps (n_history_)
    memory = check_int(getattr(model, "n_history_", model.memory), "model.memory", minimum=1)
    nj = plant.n_joints
    n_dims = getattr(model, "n_dims_", nj)
    if n_dims != nj:
        raise ValueError(f"the model predicts {n_dims} dimensions but the plant has {nj} joints")
    h = check_array(initial_history, "initial_history", ndim=(1, 2), copy=True)
    if h.ndim == 1 and memory == 1:
        h = h[None, :]
    if h.shape != (memory, nj):
        raise ValueError(
            f"initial_history must have shape (memory, n_joints) = ({memory}, {nj}), oldest row "
            f"first, radians; got an array of shape {h.shape}"
        )
    return h, check_int(n_steps, "n_steps", minimum=0)


def reading_q(m: Any, nj: int) -> np.ndarray:
    """The joints of a (rejected) reading if it has ``nj`` numbers, else NaN: (nj,), rad."""
    try:
        raw = np.asarray(m.q)
        if raw.dtype.kind not in "iuf":
            return np.full(nj, np.nan)
        q = raw.astype(float)
    except Exception:
        return np.full(nj, np.nan)
    return q if q.shape == (nj,) else np.full(nj, np.nan)


def reading_qd(m: Any, nj: int) -> np.ndarray | None:
    """The joint velocities of a reading if it has ``nj`` of them, else None: (nj,), rad/s."""
    qd = getattr(m, "qd", None)
    if qd is None:
        return None
    qd = np.array(qd, dtype=float)  # checked by the supervisor
    return qd if qd.shape == (nj,) else None


#: Setpoints of the move to the start at most (a longer move is refused, not truncated).
MAX_START_SETPOINTS = 10_000


def _command_period(plant: Plant) -> float | None:
    """Seconds one ``command`` of ``plant`` takes to reach its setpoint, if the plant says.

    The time base of the speed rule on the move to the start: a dynamic or MuJoCo plant's
    ``settle_time``, a kinematic arm's ``period``; None for a driver that declares neither
    (the measured speed is still checked).
    """
    for name in ("settle_time", "period"):
        value = getattr(plant, name, None)
        if isinstance(value, (int, float)) and np.isfinite(value) and value > 0:
            return float(value)
    return None


def start_refusal(sup: Supervisor, start: np.ndarray) -> Stop | None:
    """The rules on the start itself, before anything is sent; None if it may be approached.

    ``start`` (n_joints,), radians: finite, inside the supervisor's joint limits (with margin)
    and clear of every obstacle (:meth:`Supervisor.collision`, the point check at the start).
    """
    if start.shape != (sup.n_joints_,) or not np.all(np.isfinite(start)):
        return Stop(
            "invalid_setpoint",
            f"the start {np.array2string(start, precision=4)} is not {sup.n_joints_} finite "
            "joint angles",
        )
    return sup._limits(start, "the start: setpoint") or sup.collision(start, "the start")


def start_path(sup: Supervisor, here: np.ndarray, start: np.ndarray, period: float | None):
    """The move from ``here`` to ``start``: setpoints (n, n_joints), rad, the last the start.

    A straight joint-space line cut into the fewest equal steps that keep every joint within
    the supervisor's step bound (``max_joint_step_``) and, when ``period`` (seconds per
    command) is known, within its speed limits (``max_joint_speed_``); one setpoint when the
    arm is already there or no rule bounds the step.
    """
    delta = np.abs(start - here)
    bound = np.full(delta.shape, np.inf)  # the largest step per joint, rad
    if sup.max_joint_step_ is not None:
        bound = np.minimum(bound, sup.max_joint_step_)
    if sup.max_joint_speed_ is not None and period is not None:
        bound = np.minimum(bound, sup.max_joint_speed_ * period)
    n = max(1, int(np.ceil(np.max(delta / bound))))
    while True:
        s = np.arange(1, n + 1)[:, None] / n
        path = here + s * (start - here)
        path[-1] = start
        steps = np.abs(np.diff(np.vstack([here, path]), axis=0))
        if n >= MAX_START_SETPOINTS or np.all(steps <= bound):  # rounding: one more step
            return path
        n += 1


def _where(reader: Watchdog, nj: int) -> tuple[Stop | None, np.ndarray | None, np.ndarray]:
    """Read where the arm is before anything is sent: (stop or None, q or None, rejected q)."""
    rejected = np.full(nj, np.nan)
    try:
        arrived, m = reader.read()
    except Exception as exc:
        return Stop.from_plant_error(exc, "reading where the arm is"), None, rejected
    if not arrived or m is None:
        return (
            Stop("feedback_timeout", "the plant gave no reading of where the arm is"),
            None,
            rejected,
        )
    q, problem = parse_reading(m, nj)
    if problem is not None:
        return Stop("invalid_measurement", problem), None, reading_q(m, nj)
    return None, q, rejected


@dataclass
class Approach:
    """What the move to the start left: see :func:`approach_start`."""

    stop: Stop | None
    rejected_setpoint: np.ndarray
    rejected_measurement: np.ndarray
    qd0: np.ndarray
    last_safe: np.ndarray


def approach_start(
    reader: Watchdog, plant: Plant, sup: Supervisor, history: np.ndarray, late: str, stuck: str
) -> Approach:
    """Move the arm to the newest state of ``history`` as a checked move, under the watchdog.

    1. The start itself is checked (:func:`start_refusal`: finite, inside the limits, clear of
       the obstacles): a start that fails is refused before anything is sent.
    2. Where the arm is is read (one ``read``); a reading that is not a valid measurement
       stops the run, nothing sent.
    3. The move there (:func:`start_path`) is sent setpoint by setpoint, each through every
       setpoint rule of the supervisor (limits, step, speed, the swept collision check from
       the previous one) and each measurement through every measurement rule.

    Parameters
    ----------
    reader : Watchdog
        The loop's deadlines on ``plant.command`` and ``read``.
    plant : Plant
    sup : Supervisor
        Reset for the run.
    history : ndarray, shape (memory, n_joints)
        Radians; on success its newest row is replaced, in place, by the measured start.
    late, stuck : str
        The watchdog's messages for a late reading and a stuck command.

    Returns
    -------
    Approach
        ``stop``: why the run cannot start (message prefixed "at the start"), or None;
        ``rejected_setpoint`` / ``rejected_measurement`` (n_joints,), NaN if none; ``qd0`` the
        measured start velocity (rad/s, zeros if the plant reports none); ``last_safe`` the
        setpoint to hold on a stop: the last one whose measurement was accepted, else where
        the arm was read, else NaN (nothing to hold: nothing was sent).
    """
    nj = plant.n_joints
    start = np.array(history[-1], dtype=float)
    out = Approach(
        None, np.full(nj, np.nan), np.full(nj, np.nan), np.zeros(nj), np.full(nj, np.nan)
    )

    def fail(stop: Stop, detail: str = "") -> Approach:
        out.stop = Stop(stop.reason, f"at the start{detail}: {stop.message}")
        return out

    stop = start_refusal(sup, start)
    if stop is not None:
        out.rejected_setpoint = start
        return fail(stop, " (refused before anything was sent)")
    stop, here, out.rejected_measurement = _where(reader, nj)
    if stop is not None:
        return fail(stop, " (nothing sent)")
    out.last_safe = here.copy()
    path = start_path(sup, here, start, _command_period(plant))
    n = len(path)
    saved_period, sup.period_ = sup.period_, _command_period(plant)
    sup._last_setpoint = here.copy()  # the step, speed and swept rules run from where it is
    try:
        for i, sp in enumerate(path):
            where = f" (setpoint {i + 1} of {n} of the move there)" if n > 1 else ""
            stop = sup.check_setpoint(sp)
            if stop is not None:
                out.rejected_setpoint = sp
                return fail(stop, where)
            try:
                sent = reader.write(plant.command, sp)
                t_read = time.perf_counter()
                arrived, m = reader.read() if sent else (False, None)
                elapsed = time.perf_counter() - t_read
            except Exception as exc:
                out.rejected_setpoint = sp
                return fail(Stop.from_plant_error(exc, "moving to the start"), where)
            if not sent:
                stop = Stop("command_timeout", stuck)
            elif arrived:
                stop = sup.check_measurement(m, elapsed)
            else:
                stop = Stop("feedback_timeout", late)
            if stop is not None:
                out.rejected_setpoint = sp
                if m is not None:
                    out.rejected_measurement = reading_q(m, nj)
                return fail(stop, where)
            out.last_safe = sp.copy()
    finally:
        sup.period_ = saved_period
        sup._n_checked = 0  # the novelty rule's sizing hint counts the run's own setpoints
    history[-1] = np.asarray(m.q, dtype=float)  # the measured start
    qd = reading_qd(m, nj)
    if qd is not None:
        out.qd0 = qd
    return out
