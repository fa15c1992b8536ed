r"""Closed-loop reproduction: the paper's Fig. 2.

The operator gives the initial state; the model predicts the next setpoint from the *measured*
history (eq. 13, :math:`\hat\theta(t+1) = w^{out}_{i^*(t)}`); the plant moves to a neighbourhood
of it; the measured joints are fed back as the newest state of the delay line (eq. 12); and so
on. :func:`reproduce` runs that loop under a :class:`~vqtam.robot.Supervisor`, which can stop
it within any step, and returns a :class:`~vqtam.robot.ReproductionLog`.

Any model with ``memory`` and ``predict_next(history)`` can be driven (the baselines too). A
:class:`vqtam.TrajectoryModel` is driven through its compiled fast path (one kernel call per
step, the novelty taken from the same winner search); other models through ``predict_next``
and, if they have it, ``novelty``.

A stop is never an exception that loses the log: faults of the plant or the model end the
run with reason ``plant_error`` / ``model_error``; the log (and the file at ``log_path``)
holds every complete step. A KeyboardInterrupt writes the log, then propagates.

The loop reads in three modules, as a run goes: :mod:`~vqtam.robot.loop.start` (the
arguments, the move to the start), :mod:`~vqtam.robot.loop.cycle` (the one read -> update ->
write cycle, :func:`run_loop`) and :mod:`~vqtam.robot.loop.end` (hold, log, write).
"""

from __future__ import annotations

from typing import Any

from ..files.log import ReproductionLog
from ..plants.plant import Plant
from ..safety.supervisor import Supervisor
from .cycle import run_loop
from .end import finish_run
from .reference import SetpointSource, _FastStepper, _GenericStepper, _stepper  # noqa: F401
from .start import check_args

__all__ = ["SetpointSource", "finish_run", "reproduce", "run_loop"]


def reproduce(
    model: Any,
    plant: Plant,
    initial_history,
    n_steps: int,
    supervisor: Supervisor | None = None,
    log_path=None,
    *,
    move_to_start: bool = True,
    meta: dict[str, Any] | None = None,
) -> ReproductionLog:
    """Reproduce a learned trajectory in closed loop (Fig. 2 of the paper).

    Parameters
    ----------
    model : TrajectoryModel or any object with ``memory`` and ``predict_next``
        Fitted; its ``fast_path()`` is used when it returns a vqtam ``FastPredictor``.
    plant : Plant
        The robot (simulated or a driver).
    initial_history : array_like, shape (memory, n_joints)
        The operator's initial state(s), oldest row first, radians (e.g.
        ``model.start_histories_[0]``).
    n_steps : int
        Setpoints to produce.
    supervisor : Supervisor, optional
        Safety rules; default :meth:`Supervisor.feedback_only` (stop only on a missing or
        non-finite measurement or setpoint, and on a driver's read that has not returned
        after 1 s or a command after 10 s: the deadlines hold without a supervisor too).
    log_path : path-like, optional
        Write the log there when the run ends, however it ends (.csv or .npz, atomically),
        journaling every step to ``<log_path>.journal.csv`` meanwhile.
    move_to_start : bool, default=True
        First command the newest state of ``initial_history`` and put the measured start in
        its place (the supervisor checks it like any measurement).
    meta : dict, optional
        Extra JSON-compatible entries for ``log.meta``.

    Returns
    -------
    ReproductionLog

    Raises
    ------
    TypeError, ValueError
        Bad arguments (before anything moves). Faults during the run are stops, not errors.
    OSError
        ``log_path`` cannot be written (checked before anything moves).
    """
    history, n_steps = check_args(model, plant, initial_history, n_steps)
    return run_loop(
        model=model,
        plant=plant,
        history=history,
        n_ticks=n_steps,
        supervisor=supervisor,
        log_path=log_path,
        move_to_start=move_to_start,
        source=lambda h, qd0, need_novelty: SetpointSource(model, h, need_novelty),
        unit="step",
        done_message=f"all {n_steps} steps reproduced",
        info_head={},
        info_tail={},
        meta=meta,
    )
