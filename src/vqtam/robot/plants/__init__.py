"""The plants of the loop (the paper's Fig. 2, "robot: measure"): the interface a driver
implements, the simulated arms (kinematic, dynamic, MuJoCo), the arm models and their world.

=====================  ==========================================================================
:mod:`.plant`          the :class:`Plant` interface, :class:`Measurement`, the simulated base
:mod:`.kinematic`      an arm that reaches a neighbourhood of each setpoint
:mod:`.dynamic`        the toolbox's rigid-body dynamics under a joint controller at 1 kHz
:mod:`.controllers`    its joint controllers and default gains; :mod:`.quintic_move` its moves
:mod:`.mujoco`         the PUMA 560 (and any URDF/MJCF arm) in MuJoCo
:mod:`.rigid_body`     the simulated arm with parametric changes (payload, masses, friction)
:mod:`.arms`           arm models by name; :mod:`.kinematics` forward kinematics on them
:mod:`.obstacles`      the world around the arm: floor, boxes, spheres
:mod:`.arm_geometry`   collision capsules of :mod:`.arm_meshes`, fitted by :mod:`.capsule_fit`
=====================  ==========================================================================
"""
