"""What the arm is taught to follow: the paper's four eights, dense eights, via points.

=========================  ======================================================================
:mod:`.eights`             the four 9-state figure-eights in front of the PUMA 560
:mod:`.eight_states`       :class:`Eight`: one eight's states and what is asked of them
:mod:`.eight_shapes`       the four eights' curves (lemniscates) before they are solved
:mod:`.dense_paths`        dense eights at the control rate
:mod:`.placement`          an eight placed in any arm's workspace
:mod:`.ik`                 joint states for a Cartesian path (the toolbox's ``ikine_LM``)
:mod:`.via_points`         Cartesian via points from a file, solved into joint via points
=========================  ======================================================================
"""
