"""The one loop of every reproduction: read -> update -> write, at any rate.

:func:`run_loop` is the cycle of the paper's Fig. 2 that :func:`vqtam.robot.reproduce` (one
setpoint per step) and :func:`vqtam.robot.reproduce_dense` (one reference sample per control
tick) share; what varies is the reference source (:mod:`vqtam.robot.loop.reference`). The start is
:mod:`~vqtam.robot.loop.start`'s, the end :mod:`~vqtam.robot.loop.end`'s.
"""

from __future__ import annotations

import contextlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..files import LogJournal, journal_path
from ..files.log import ReproductionLog
from ..plants.joint_units import per_kind
from ..plants.plant import Plant
from ..safety.supervisor import Stop, Supervisor
from .end import finish_run
from .signals import StopSignal, signals_deferred, stop_on_signals
from .start import approach_start, reading_q, reading_qd
from .watchdog import Watchdog

__all__ = ["run_loop"]


def _describe(obj: Any) -> str:
    text = repr(obj)
    return text if len(text) <= 300 else text[:297] + "..."


def _check_log_path(log_path) -> Path | None:
    """``log_path`` as a Path ending in .csv or .npz, or None; raises before anything moves."""
    if log_path is None:
        return None
    log_path = Path(log_path)
    if log_path.suffix.lower() not in (".csv", ".npz"):
        raise ValueError(f"log_path must end in .csv or .npz, got {str(log_path)!r}")
    if log_path.is_dir():
        raise IsADirectoryError(f"log_path {log_path} is a directory")
    return log_path


#: Bytes a tick keeps, per joint and fixed (the loop's arrays, the log's, the CSV text).
_TICK_BYTES_PER_JOINT, _TICK_BYTES = 80, 400


def _check_size(n_ticks: int, nj: int, unit: str, logged: bool) -> None:
    """Refuse, before anything moves or is written, a run whose log cannot fit in memory."""
    from ..._validation import available_memory

    need = float(n_ticks) * (_TICK_BYTES_PER_JOINT * nj + _TICK_BYTES * (2 if logged else 1))
    avail = available_memory()
    if need > 0.8 * avail:
        raise ValueError(
            f"{n_ticks:,} {unit}s x {nj} joints need about {need / 1e9:.3g} GB for the log; "
            f"about {avail / 1e9:.3g} GB is available: ask for fewer {unit}s (a shorter "
            "duration)"
        )


def _run_info(plant, model, sup, n_ticks, move_to_start, info_head, info_tail, meta) -> dict:
    """``log.meta`` of a run: what ran, under which rules; raises if it is not JSON."""
    info = {
        "plant": _describe(plant),
        "model": _describe(model),
        "supervisor": _describe(sup),
        **info_head,
        "n_steps_requested": n_ticks,
        "move_to_start": bool(move_to_start),
        "novelty_threshold": sup.novelty_meta(),
        "max_joint_step": None if sup.max_joint_step_ is None else sup.max_joint_step_.tolist(),
        **sup.info(),
        **info_tail,
        **(meta or {}),
    }
    pris = getattr(sup, "prismatic_", None)
    if pris is not None and np.any(pris):  # metres on these joints (log columns *_m)
        info["joint_units"] = ["m" if p else "rad" for p in pris]
    try:
        json.dumps(info)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"meta must hold JSON-compatible values only ({exc})") from None
    return info


def _watchdog_messages(reader: Watchdog, sup: Supervisor) -> tuple[str, str]:
    """The stop messages of a late reading and of a stuck command (empty without a deadline)."""
    late = (
        f"the plant's read() had not returned after {reader.deadline:.3f} s, above the timeout "
        f"{sup.timeout:g} s (the loop's watchdog)"
        if sup.timeout is not None
        else ""
    )
    stuck = (
        f"the plant's command had not returned after {sup.command_timeout:g} s, the command "
        "timeout (the loop's watchdog)"
        if sup.command_timeout is not None
        else ""
    )
    return late, stuck


def _tick_watch(sup: Supervisor, plant: Plant) -> dict:
    """What the plant saw at every control tick, for ``log.meta``: the largest following
    error (rad) and joint speeds (rad/s), and the ticks at a torque limit (None: the plant
    does not count them), and the torque limits in force (N m; None: none, as asked)."""
    peak = getattr(sup, "peak_speed_seen_", None)
    sat, n = getattr(plant, "saturated_steps", None), getattr(plant, "n_steps", None)
    out = {
        "max_following_error_seen": float(getattr(sup, "max_following_error_seen_", 0.0)),
        "peak_joint_speed_seen": None if peak is None else np.asarray(peak).tolist(),
        "torque_saturated_steps": None if sat is None else int(sat),
        "physics_steps": None if n is None else int(n),
    }
    if hasattr(plant, "torque_limits"):  # N m, or None: run without limits, as asked
        lim = plant.torque_limits
        out["torque_limits"] = None if lim is None else np.asarray(lim, dtype=float).tolist()
    return out


def _worst(sup: Supervisor, worst: float) -> str:
    """The largest tracking error for the completed message: deg, or for an arm with a
    prismatic joint deg (revolute) and mm (prismatic) apart, never one number of both."""
    pris = getattr(sup, "prismatic_", None)
    peak = getattr(sup, "tracking_peak_", None)
    if pris is None or peak is None or not np.any(pris):
        return f"{np.rad2deg(worst):.3f} deg"
    kinds = per_kind(peak, pris)
    parts = [f"{kinds[k].max():.3f} {k}" for k in kinds]
    return parts[0] if len(parts) == 1 else f"{parts[0]} (revolute), {parts[1]} (prismatic)"


def run_loop(**kwargs: Any) -> ReproductionLog:
    """The one read -> update -> write cycle of every reproduction (:func:`_run_loop`), with
    SIGTERM and SIGHUP taken as a stop like Ctrl-C (:mod:`vqtam.robot.loop.signals`)."""
    with stop_on_signals():
        return _run_loop(**kwargs)


def _run_loop(
    *,
    model: Any,
    plant: Plant,
    history: np.ndarray,
    n_ticks: int,
    supervisor: Supervisor | None,
    log_path,
    move_to_start: bool,
    source,
    unit: str,
    done_message: str,
    info_head: dict[str, Any],
    info_tail: dict[str, Any],
    meta: dict[str, Any] | None,
    period: float | None = None,
    context=None,
) -> ReproductionLog:
    """The one read -> update -> write cycle of every reproduction, at any rate.

    Every tick: ``source.next`` (update: the model's reference from the measured joints), the
    supervisor's setpoint rules, ``source.write`` (write: command or track) and ``read``, each
    under the loop's own deadline (:class:`~vqtam.robot.loop.watchdog.Watchdog`), the measurement
    rules, the journal. Any fault is a stop: the log holds every complete tick and the plant holds
    the last safe setpoint (:func:`finish_run`).

    Parameters
    ----------
    history : ndarray, shape (memory, n_joints)
        Checked initial history (replaced by the measured start when ``move_to_start``).
    n_ticks : int
    source : callable (history, qd0, need_novelty) -> reference source
        See :class:`SetpointSource`; built after the start is measured.
    unit : str
        What a tick is called in messages ("step", "tick").
    done_message : str
        The stop message of a completed run.
    info_head, info_tail : dict
        Entries of ``log.meta`` before and after the common ones.
    period : float, optional
        Seconds per tick when the plant keeps a fixed rate (the speed rule's time base).
    context : context manager, optional
        Entered around the ticks (e.g. serial numba kernels).
    """
    log_path = _check_log_path(log_path)
    _check_size(n_ticks, plant.n_joints, unit, log_path is not None)
    sup = Supervisor.feedback_only() if supervisor is None else supervisor
    if not isinstance(sup, Supervisor):
        raise TypeError(f"supervisor must be a vqtam.robot.Supervisor, got {type(sup).__name__}")
    nj = plant.n_joints
    sup.reset(plant, model, history[-1], None, period=period)
    info = _run_info(plant, model, sup, n_ticks, move_to_start, info_head, info_tail, meta)
    setpoints = np.full((n_ticks, nj), np.nan)  # allocated before the journal exists
    measured = np.full((n_ticks, nj), np.nan)
    times = np.zeros((n_ticks, 5))  # timestamp, step, model, supervisor, plant
    journal = LogJournal(journal_path(log_path), nj, info) if log_path is not None else None
    journal_ok = journal is not None
    reader = Watchdog(plant, sup.timeout, sup.command_timeout)

    rejected_sp = np.full(nj, np.nan)
    rejected_m = np.full(nj, np.nan)
    last_safe = history[-1].copy()
    stop: Stop | None = None
    n_done = 0
    interrupted = False
    qd0 = np.zeros(nj)
    late, stuck = _watchdog_messages(reader, sup)
    try:
        if move_to_start:
            start = approach_start(reader, plant, sup, history, late, stuck)
            stop, rejected_sp, rejected_m = (
                start.stop,
                start.rejected_setpoint,
                start.rejected_measurement,
            )
            qd0, last_safe = start.qd0, start.last_safe
        if journal is not None:
            journal.start(history)
        ref = None
        if stop is None:
            try:
                ref = source(history, qd0, sup.novelty_request)
            except Exception as exc:
                stop = Stop("model_error", f"{type(exc).__name__}: {exc}")
        meas_q = history[-1].copy()
        meas_qd = qd0.copy()
        perf = time.perf_counter
        direct, sent = reader.direct_command, True
        with context if context is not None else contextlib.nullcontext():
            for k in range(n_ticks if stop is None else 0):
                t0 = perf()
                try:
                    sp, qd_r, qdd_r, nov = ref.next(meas_q, meas_qd)
                except Exception as exc:
                    stop = Stop("model_error", f"{unit} {k}: {type(exc).__name__}: {exc}")
                    break
                t1 = perf()
                stop = sup.check_setpoint(sp, nov)
                t2 = perf()
                if stop is not None:
                    rejected_sp = sp if np.shape(sp) == (nj,) else rejected_sp
                    break
                try:
                    if direct:  # a simulator: no hand-over to the watchdog's thread
                        ref.write(plant, sp, qd_r, qdd_r)
                    else:
                        sent = reader.write(ref.write, plant, sp, qd_r, qdd_r)
                    t_read = perf()
                    arrived, m = reader.read() if sent else (False, None)
                    t3 = perf()
                except Exception as exc:
                    stop = Stop.from_plant_error(exc, f"{unit} {k}")
                    rejected_sp = sp
                    break
                if not sent:
                    stop = Stop("command_timeout", f"{unit} {k}: {stuck}")
                    rejected_sp = sp
                    break
                stop = sup.check_measurement(m, t3 - t_read) if arrived else None
                if not arrived:
                    stop = Stop("feedback_timeout", f"{unit} {k}: {late}")
                t4 = perf()
                if stop is not None:
                    rejected_sp = sp
                    if m is not None:
                        rejected_m = reading_q(m, nj)
                    break
                meas_q = np.array(m.q, dtype=float)
                meas_qd = reading_qd(m, nj)
                setpoints[k] = sp
                measured[k] = meas_q
                step_times = (t4 - t0, t1 - t0, (t2 - t1) + (t4 - t3), t3 - t2)
                if journal_ok:
                    try:
                        journal.append(k, m.timestamp, step_times, sp, meas_q)
                    except (OSError, ValueError) as exc:  # a full disk must not stop the loop
                        info["journal_error"] = f"{type(exc).__name__}: {exc}"
                        journal_ok = False
                times[k] = (m.timestamp, perf() - t0, *step_times[1:])
                # one statement, no call inside: a signal between the two would hold a step
                # the log does not hold (seen under load: held step 9 of an 8-step log)
                last_safe, n_done = sp, k + 1
    except KeyboardInterrupt as exc:
        interrupted = exc if isinstance(exc, StopSignal) else True
        what = exc.name if isinstance(exc, StopSignal) else "KeyboardInterrupt"
        stop = Stop("interrupted", f"{what} after {n_done} {unit}s")
    except Exception as exc:  # a fault of the supervisor itself must still hold the arm
        stop = Stop("supervisor_error", f"{unit} {n_done}: {type(exc).__name__}: {exc}")
    finally:
        reader.close()

    worst = getattr(sup, "max_tracking_error_seen_", 0.0)
    info["max_tracking_error_seen"] = worst
    info.update(_tick_watch(sup, plant))
    if stop is None:
        # a run that completed is never silent about how far the arm was from its setpoints
        stop = Stop("completed", f"{done_message}; largest tracking error {_worst(sup, worst)}")
    with signals_deferred():  # a SIGTERM now is delivered once the log is safe
        return finish_run(
            plant=plant,
            stop=stop,
            n_done=n_done,
            last_safe=last_safe,
            setpoints=setpoints,
            measured=measured,
            times=times,
            history=history,
            rejected_sp=rejected_sp,
            rejected_m=rejected_m,
            info=info,
            journal=journal,
            log_path=log_path,
            interrupted=interrupted,
            hold=reader.hold,
        )
