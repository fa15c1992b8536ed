"""The study's experiments: what each trial runs and records (radians).

=========================  ======================================================================
:mod:`.paper`              E1-E7, the paper's experiments, one (eight, seed) per trial
:mod:`.e8_paths`           E8's trajectories: closed paths passing a stretch of L states twice
:mod:`.e8_stretch`         E8: the memory a trajectory needs against its repeated stretch
:mod:`.e9_recovery`        E9: back to the eight from a wrong start
:mod:`._extra`             what E8 and E9 share: trials keyed by table, flat records
=========================  ======================================================================
"""

from .paper import dynamic_unit, kinematic_unit, n_training_pairs

__all__ = ["dynamic_unit", "kinematic_unit", "n_training_pairs"]
