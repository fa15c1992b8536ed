"""The supervisor of the loop (the paper's Fig. 2, "supervisor: safety") and its rules.

=========================  ======================================================================
:mod:`.supervisor`         :class:`Supervisor`: the rules that stop the loop within a step
:mod:`.run_setup`          one run's thresholds in force (``reset``) and their record (``info``)
:mod:`.setpoint_rules`     rules on a setpoint before it is sent
:mod:`.motion_rules`       rules on a measurement (validity, freshness, the measured motion)
:mod:`.rules`              stop reasons and the stateless measurement rules
:mod:`.thresholds`         the thresholds of one run, from the plant and the model
:mod:`.collision`          the skeleton against obstacles, swept along a motion
:mod:`.arm_collision`      the arm's capsules against obstacles and itself, swept
:mod:`.capsule_kernels`    compiled frames and capsule distances
:mod:`.tick_kernel`        the per-tick swept check in one compiled call
=========================  ======================================================================
"""
