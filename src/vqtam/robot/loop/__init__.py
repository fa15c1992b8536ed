"""The loop of the paper's Fig. 2: teach, then reproduce in closed loop, at any rate.

=========================  ======================================================================
:mod:`.closed`             :func:`reproduce`: the setpoint loop (the paper's Fig. 2)
:mod:`.start`              the arguments checked, the arm moved to the start
:mod:`.cycle`              the one read -> update -> write cycle (:func:`run_loop`)
:mod:`.end`                hold the arm, build the log, write it
:mod:`.reference`          what the model commands at each tick (setpoints, the fast path)
:mod:`.watchdog`           the loop's own deadlines on a driver's ``read`` and ``command``
:mod:`.dense`              :func:`reproduce_dense`: the loop at the control rate (1 kHz);
                           :mod:`.dense_per_step`, :mod:`.dense_via_points` its two modes,
                           :mod:`.dense_score` a run against the desired dense path
:mod:`.teach`              walk-through teaching: record the states the plant reached
=========================  ======================================================================
"""

from .closed import SetpointSource, finish_run, reproduce, run_loop

__all__ = ["SetpointSource", "finish_run", "reproduce", "run_loop"]
