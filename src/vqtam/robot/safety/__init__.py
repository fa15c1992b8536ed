"""The supervisor of the loop (the paper's Fig. 2, "supervisor: safety") and its rules.

=========================  ======================================================================
:mod:`.supervisor`         :class:`Supervisor`: the rules that stop the loop within a step
:mod:`.setpoint_rules`     rules on a setpoint before it is sent
:mod:`.motion_rules`       rules on the measured motion (speed, tracking, frozen, echoed)
:mod:`.rules`              stop reasons and the stateless measurement rules
:mod:`.thresholds`         the thresholds of one run, from the plant and the model
:mod:`.collision`          the arm against obstacles, swept along a motion
=========================  ======================================================================
"""
