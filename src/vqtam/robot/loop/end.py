"""The end of a reproduction: hold the arm, build the log, write it safely.

:func:`finish_run` ends every run of the one loop (:func:`vqtam.robot.loop.cycle.run_loop`),
however it ended: a completed run, a stop, a fault, a KeyboardInterrupt.
"""

from __future__ import annotations

import numpy as np

from ..files import LogJournal
from ..files.log import ReproductionLog
from ..plants.plant import Plant
from ..safety.supervisor import Stop

__all__ = ["finish_run"]


def finish_run(
    *,
    plant: Plant,
    stop: Stop,
    n_done: int,
    last_safe: np.ndarray,
    setpoints: np.ndarray,
    measured: np.ndarray,
    times: np.ndarray,
    history: np.ndarray,
    rejected_sp: np.ndarray,
    rejected_m: np.ndarray,
    info: dict,
    journal: LogJournal | None,
    log_path,
    interrupted: bool | BaseException,
    hold=None,
) -> ReproductionLog:
    """End a run of :func:`reproduce` or :func:`vqtam.robot.reproduce_dense`.

    Holds the last safe setpoint unless the run completed (or nothing was sent: a start
    refused before the first command leaves ``last_safe`` NaN and the arm untouched),
    computes the end-effector path, builds the log, writes it atomically (keeping the journal
    if that fails) and re-raises a KeyboardInterrupt (or the
    :class:`~vqtam.robot.loop.signals.StopSignal` given as ``interrupted``) that arrived during the
    run, after the log is safe.

    ``times`` has columns timestamp, step, model, supervisor and plant time (s); the arrays
    are cut to the ``n_done`` complete steps. ``hold(setpoint) -> None or why not`` holds the
    arm (default ``plant.hold``; the loop passes its watchdog's, with the command deadline).
    """
    nj = setpoints.shape[1]
    held = np.full(nj, np.nan)
    message = stop.message
    if stop.reason != "completed" and not np.all(np.isfinite(last_safe)):
        message += "; not held: nothing was sent to the arm"
    elif stop.reason != "completed":
        try:
            why = (hold or plant.hold)(last_safe)
            if why:
                message += f"; holding the last safe setpoint failed ({why})"
            else:
                held = last_safe.copy()
        except KeyboardInterrupt:
            interrupted = True
            message += "; interrupted while holding the last safe setpoint"
        except Exception as exc:
            message += f"; holding the last safe setpoint failed ({type(exc).__name__}: {exc})"

    n = n_done
    try:
        robot = plant.robot
    except Exception:
        robot = None
    file_arm = getattr(plant, "robot_file", None)
    if file_arm is not None:  # a URDF/MJCF arm: its name, file and joints (issue 16)
        info.setdefault("robot", str(getattr(plant, "robot_name", file_arm)))
        info.setdefault("robot_file", str(file_arm))
        info.setdefault("joints", list(getattr(plant, "joint_names", [])))
    elif robot is not None:  # the arm's name, for figures drawn from the log (robot-arms)
        from ..plants.arms import arm_name

        info.setdefault("robot", arm_name(robot))
    ee = np.full((n, 3), np.nan)
    if robot is not None and n:
        from ..plants.kinematics import ee_positions

        try:
            ee = ee_positions(measured[:n], robot)
        except Exception:
            ee = np.full((n, 3), np.nan)
    log = ReproductionLog(
        setpoints=setpoints[:n].copy(),
        measured=measured[:n].copy(),
        timestamps=times[:n, 0].copy(),
        step_time=times[:n, 1].copy(),
        model_time=times[:n, 2].copy(),
        supervisor_time=times[:n, 3].copy(),
        plant_time=times[:n, 4].copy(),
        ee_positions=ee,
        initial_history=history,
        stop_reason=stop.reason,
        stop_message=message,
        stop_step=n,
        held_setpoint=held,
        rejected_setpoint=rejected_sp,
        rejected_measurement=rejected_m,
        meta=info,
    )
    if journal is not None:
        try:
            log.save(log_path)
        except BaseException:
            journal.close(remove=False)  # keep the journal: it holds every step
            raise
        journal.close(remove=True)
    if isinstance(interrupted, BaseException):
        raise interrupted  # a StopSignal (SIGTERM, SIGHUP), once the log is safe
    if interrupted:
        raise KeyboardInterrupt
    return log
