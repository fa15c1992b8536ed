r"""Reproduction at the control rate: a learned dense trajectory on the dynamic PUMA at 1 kHz.

The paper's loop (Fig. 2) commands one state per step and lets the robot settle. A dense
trajectory (hundreds of states, e.g. :meth:`vqtam.robot.Eight.dense`) is meant to be played at
the rate of the joint controller. :func:`reproduce_dense` does it in two ways, with the
measured joints fed back to the model and the :class:`~vqtam.robot.Supervisor` applied at every
control tick either way:

``mode="per_step"``
    The model is the trajectory generator: trained on states one control tick ``plant.dt``
    apart, it predicts theta_hat(t + dt) (eq. 13) from the last ``memory`` *measured* ticks,
    and that prediction is the controller's reference for the next tick. A position alone is
    not enough at 1 kHz: the reference is one tick ahead of the arm, so a position error of
    v dt gives the controller almost nothing to act on, and the arm crawls. The reference
    therefore carries feedforward (``feedforward``):

    - ``"implied"`` (default): the velocity that takes the arm from where it was measured to
      the prediction in one tick, qd_r = (theta_hat(t + dt) - theta(t)) / dt, and its change
      per tick as qdd_r. The model's output then sets the speed along the path, as the
      learned state-to-velocity map of a dynamical-system controller does.
    - ``"difference"``: finite differences of consecutive predictions, as a plain
      position-streaming driver would compute them.
    - ``"none"``: the prediction as a step reference (what ``DynamicPuma(settle_time=dt)``
      does through :meth:`~vqtam.robot.DynamicPuma.command`).

``mode="via_points"``
    The model is a planner of via points ``via_period`` seconds apart (trained on the dense
    trajectory sampled at that period). At each via point it predicts the next one from the
    last ``memory`` measured via points, and one more by feeding that prediction back (a
    look-ahead used only for the velocity there); the toolbox's ``jtraj`` (a quintic) joins
    the start of the segment to the predicted via point at 1 kHz:

    - the segment starts (``segment_start``) at the joints and velocities *measured* at the
      via point (default), so that every plan starts where the arm is, as the prediction
      does; ``"reference"`` continues from the end of the previous segment instead (a
      continuous reference, but the plan then runs ahead of or behind the arm by its
      tracking error and the model, fed the measured arm, corrects in jumps);
    - ``interpolation="jtraj"`` (default) ends the segment with the central difference
      (p(j + 2) - p(j)) / (2 via_period) of the predictions as the velocity at the via point,
      so the arm passes through the via points without stopping; ``"jtraj_rest"`` keeps the
      toolbox's default boundary conditions, at rest at every via point (stop and go).

    The toolbox's ``mstraj`` is not offered for this receding-horizon use: its first sample is
    not ``q0`` and at 1 ms samples its initial blend does not honour ``qd0``, so consecutive
    segments do not join; it passes near, not through, its via points. ``ctraj`` interpolates
    poses and would need inverse kinematics at every tick.

What the plant must offer (:class:`~vqtam.robot.DynamicPuma` does): a control step ``dt``
(seconds) and ``track(q_ref, qd_ref, qdd_ref)``, which tracks one reference sample per control
tick; plus the :class:`~vqtam.robot.Plant` interface (``read``, ``hold``, ``qlim``, ...).

The result is a :class:`~vqtam.robot.ReproductionLog` with one row per control tick:
``setpoints`` is the reference position of the tick, ``measured`` the joints at its end;
``model_time`` is the prediction and, at a via point, the interpolation (a buffer read in
between). :func:`vqtam.robot.loop.dense_score.score_dense` compares the
measured joints with the desired dense path after aligning time by the best constant delay.

While the loop runs, numba's thread count is set to 1 for the calling thread (and restored
after): the core's winner search is a parallel kernel, and starting a parallel region for a
single query costs more than the query on a loaded 2-core machine (measured: ``predict_next``
of a 200-neuron LLM 40-80 us with one thread, 260-450 us with two).

The modes are modules of their own (:mod:`~vqtam.robot.loop.dense_per_step`,
:mod:`~vqtam.robot.loop.dense_via_points`), and so are the dense paths
(:mod:`~vqtam.robot.paths.dense_paths`); this module checks the arguments and runs the one loop.
"""

from __future__ import annotations

import contextlib
from typing import Any

from ..._validation import check_choice, check_real
from ..files.log import ReproductionLog
from ..paths.dense_paths import dense_eight, min_segment_time, peak_joint_speed
from ..plants.plant import Plant
from ..safety.supervisor import Supervisor
from .cycle import run_loop
from .dense_per_step import FEEDFORWARDS, PerStep
from .dense_via_points import INTERPOLATIONS, SEGMENT_STARTS, ViaPoints
from .start import check_args

__all__ = [
    "FEEDFORWARDS",
    "INTERPOLATIONS",
    "MODES",
    "SEGMENT_STARTS",
    "dense_eight",
    "min_segment_time",
    "peak_joint_speed",
    "reproduce_dense",
]

#: Ways of reproducing at the control rate: name -> description.
MODES = {
    "per_step": "the model predicts the reference of every control tick",
    "via_points": "the model predicts via points, the toolbox's jtraj interpolates at 1 kHz",
}


@contextlib.contextmanager
def _serial_kernels():
    """numba's thread count 1 for this thread while the loop runs (see the module docstring)."""
    try:
        import numba

        before = numba.get_num_threads()
        numba.set_num_threads(1)
    except (ImportError, RuntimeError, ValueError):
        yield
        return
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _check_plant(plant: Any) -> float:
    if not isinstance(plant, Plant):
        raise TypeError(f"plant must be a vqtam.robot.Plant, got {type(plant).__name__}")
    if not callable(getattr(plant, "track", None)) or not hasattr(plant, "dt"):
        raise TypeError(
            f"plant must have a control step `dt` and `track(q_ref, qd_ref, qdd_ref)` (e.g. "
            f"vqtam.robot.DynamicPuma), got {type(plant).__name__}"
        )
    return check_real(plant.dt, "plant.dt", low=0.0, low_open=True)


def reproduce_dense(
    model: Any,
    plant: Plant,
    initial_history,
    duration_s: float,
    mode: str = "per_step",
    *,
    via_period: float | None = None,
    interpolation: str = "jtraj",
    segment_start: str = "measured",
    feedforward: str = "implied",
    supervisor: Supervisor | None = None,
    log_path=None,
    move_to_start: bool = True,
    meta: dict[str, Any] | None = None,
) -> ReproductionLog:
    """Reproduce a learned trajectory in closed loop at the plant's control rate.

    Parameters
    ----------
    model : TrajectoryModel or any object with ``memory`` and ``predict_next``
        Fitted on states ``plant.dt`` apart (``"per_step"``) or ``via_period`` apart
        (``"via_points"``); the model does not record its sample time, so this is the
        caller's promise.
    plant : Plant with ``dt`` and ``track``
        E.g. :class:`~vqtam.robot.DynamicPuma` (1 kHz).
    initial_history : array_like, shape (memory, n_joints)
        The operator's initial states at the model's sample time, oldest row first, radians
        (e.g. ``model.start_histories_[0]``).
    duration_s : float
        Simulated seconds to reproduce; ``round(duration_s / plant.dt)`` control ticks.
    mode : {"per_step", "via_points"}, default="per_step"
        See the module docstring.
    via_period : float, optional
        Seconds between via points, a whole number of control ticks; required with
        ``"via_points"``.
    interpolation : {"jtraj", "jtraj_rest"}, default="jtraj"
        Between via points (``"via_points"`` only).
    segment_start : {"measured", "reference"}, default="measured"
        Where each via-point segment starts (``"via_points"`` only); see the module
        docstring.
    feedforward : {"implied", "difference", "none"}, default="implied"
        Reference velocity and acceleration of ``"per_step"``.
    supervisor : Supervisor, optional
        Checked at every tick: the setpoint rules on each reference sample (the novelty rule
        where the model predicts: every tick, or every via point) and the measurement rules
        on each measurement. Default :meth:`Supervisor.feedback_only`. The ``"auto"``
        velocity bound is 1.5 x the largest *training* step + 2 deg per checked sample: per
        tick for ``"per_step"``, but per via point (loose for a tick) for ``"via_points"``;
        give ``max_joint_step`` (rad per tick) for a bound per tick.
    log_path : path-like, optional
        Write the log there when the run ends (.csv or .npz, atomically), journaling every
        tick to ``<log_path>.journal.csv`` meanwhile.
    move_to_start : bool, default=True
        First ``plant.command`` the newest state of ``initial_history`` (the plant settles
        there) and put the measured start in its place.
    meta : dict, optional
        Extra JSON-compatible entries for ``log.meta``.

    Returns
    -------
    ReproductionLog
        One row per control tick; ``meta`` records the mode, dt and the options.

    Raises
    ------
    TypeError, ValueError
        Bad arguments (before anything moves). Faults during the run are stops, not errors.
    """
    dt = _check_plant(plant)
    check_choice(mode, "mode", MODES)
    history, _ = check_args(model, plant, initial_history, 0)
    duration_s = check_real(duration_s, "duration_s", low=0.0)
    n_ticks = round(duration_s / dt)
    stride = 1
    if mode == "via_points":
        if via_period is None:
            raise ValueError("mode='via_points' needs via_period (seconds between via points)")
        via_period = check_real(via_period, "via_period", low=0.0, low_open=True)
        stride = round(via_period / dt)
        if stride < 1 or abs(stride * dt - via_period) > 1e-9 * max(1.0, via_period):
            raise ValueError(
                f"via_period must be a whole number of control ticks of {dt:g} s, got "
                f"{via_period!r}"
            )
        check_choice(interpolation, "interpolation", INTERPOLATIONS)
        check_choice(segment_start, "segment_start", SEGMENT_STARTS)
    else:
        check_choice(feedforward, "feedforward", FEEDFORWARDS)
    if mode == "per_step":

        def source(h, qd0, need_novelty):
            return PerStep(model, h, need_novelty, feedforward, dt, qd0)

        tail = {"feedforward": feedforward}
    else:

        def source(h, qd0, need_novelty):
            return ViaPoints(model, h, need_novelty, interpolation, segment_start, stride, dt, qd0)

        tail = {
            "via_period": stride * dt,
            "interpolation": interpolation,
            "segment_start": segment_start,
        }
    return run_loop(
        model=model,
        plant=plant,
        history=history,
        n_ticks=n_ticks,
        supervisor=supervisor,
        log_path=log_path,
        move_to_start=move_to_start,
        source=source,
        unit="tick",
        done_message=f"all {n_ticks} control ticks reproduced",
        info_head={"mode": mode, "dt": dt, "duration_s": duration_s},
        info_tail=tail,
        meta=meta,
        period=dt,
        context=_serial_kernels(),
    )
