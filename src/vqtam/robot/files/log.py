"""The record of one closed-loop reproduction (what :func:`vqtam.robot.reproduce` returns).

Row k of every per-step array is step k of the loop: the model's setpoint theta_hat(k + 1)
(eq. 13), sent to the plant, and the joints the plant then measured, which were fed back. Only
complete steps are rows: a step stopped by the supervisor is not a row; what it rejected is
kept in ``rejected_setpoint`` / ``rejected_measurement``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ReproductionLog"]


#: The file format's reader and writer (:mod:`vqtam.robot.files.logfile` puts them here when it
#: is imported, which importing this package always does first): the record knows its files
#: without importing the module that imports the record.
FORMAT: dict[str, Any] = {}


@dataclass(eq=False)
class ReproductionLog:
    """Log of a reproduction; save with :meth:`save`, read with :meth:`load`.

    Attributes
    ----------
    setpoints : ndarray, shape (n_steps, n_joints)
        Commanded setpoints, radians.
    measured : ndarray, shape (n_steps, n_joints)
        Joints measured after each command (fed back to the model), radians.
    timestamps : ndarray, shape (n_steps,)
        Timestamps of the measurements, seconds on the plant's clock.
    step_time, model_time, supervisor_time, plant_time : ndarray, shape (n_steps,)
        Wall-clock seconds of each step: all of it, in the model's prediction, in the
        supervisor's checks, in the plant's command + read.
    ee_positions : ndarray, shape (n_steps, 3)
        End-effector positions of the measured joints by the toolbox's forward kinematics,
        metres (NaN when the plant has no kinematic model).
    initial_history : ndarray, shape (memory, n_joints)
        The history the model started from, oldest row first (its last row is the measured
        start when the loop moved the arm there).
    stop_reason : str
        A key of :data:`vqtam.robot.STOP_REASONS` (``"completed"`` when all steps ran).
    stop_message : str
        What happened, for people.
    stop_step : int
        Index of the step at which the loop stopped, equal to the number of complete rows
        (``n_steps`` requested when completed).
    held_setpoint : ndarray, shape (n_joints,)
        The last safe setpoint the plant was told to hold (NaN when completed).
    rejected_setpoint, rejected_measurement : ndarray, shape (n_joints,)
        What the stopping rule rejected (NaN where nothing was).
    meta : dict
        Free-form JSON-compatible description (plant, model, supervisor, eight, ...).
    """

    setpoints: np.ndarray
    measured: np.ndarray
    timestamps: np.ndarray
    step_time: np.ndarray
    model_time: np.ndarray
    supervisor_time: np.ndarray
    plant_time: np.ndarray
    ee_positions: np.ndarray
    initial_history: np.ndarray
    stop_reason: str
    stop_message: str
    stop_step: int
    held_setpoint: np.ndarray
    rejected_setpoint: np.ndarray
    rejected_measurement: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    #: names of the per-step arrays, in file order
    STEP_ARRAYS = (
        "timestamps",
        "step_time",
        "model_time",
        "supervisor_time",
        "plant_time",
        "setpoints",
        "measured",
        "ee_positions",
    )

    def __repr__(self) -> str:
        return (
            f"ReproductionLog({self.n_steps} steps, stop_reason={self.stop_reason!r}, "
            f"stop_step={self.stop_step})"
        )

    @property
    def n_steps(self) -> int:
        """Number of complete steps (rows)."""
        return len(self.setpoints)

    @property
    def n_joints(self) -> int:
        return self.setpoints.shape[1]

    @property
    def completed(self) -> bool:
        """True when every requested step ran."""
        return self.stop_reason == "completed"

    def trajectory(self, include_start: bool = False) -> np.ndarray:
        """The measured joint trajectory, shape (n_steps [+ 1], n_joints), radians."""
        if include_start:
            return np.vstack([self.initial_history[-1:], self.measured])
        return self.measured.copy()

    def save(self, path) -> Any:
        """Write atomically as .csv (header with units, comments with the stop) or .npz."""
        return FORMAT["write"](self, path)

    @classmethod
    def load(cls, path) -> ReproductionLog:
        """Read a log written by :meth:`save` (or a journal left by an interrupted run)."""
        return FORMAT["read"](path)
