"""Running the study: the protocol every trial follows, the sweeps, the whole study.

=========================  ======================================================================
:mod:`.protocol`           teach on the plant, train, reproduce in closed loop; seeds
:mod:`.protocol_measure`   measure a reproduction against the eight (eq. 14, the order)
:mod:`.protocol_noise`     noise on the model's input (Fig. 4b)
:mod:`.sweep`              :class:`Task`, :func:`run_trials`: serially, joblib or Dask
:mod:`.forked`             :func:`forked_workers`: workers forked after the imports (Linux)
:mod:`.run`                :func:`run_study`: build the trials, run them, collate
=========================  ======================================================================
"""
