"""The robot loop: a simulated PUMA 560, figure-eights, teaching, closed-loop reproduction.

The paper's Fig. 2 as a library, on roboticstoolbox-python's PUMA 560 (imported lazily):

=========================  =====================================================================
:class:`Plant`             what the loop needs from a robot (a ROS 2 / SDK driver implements it)
:class:`Measurement`       one joint reading with its timestamp
:class:`KinematicArm`      any arm: reaches each setpoint up to a Gaussian tracking error
:class:`DynamicArm`        any arm: the toolbox's dynamics, computed-torque or PD + gravity, 1 kHz
:class:`KinematicPuma`     the PUMA 560 preset of :class:`KinematicArm` (:class:`DynamicPuma`)
:func:`resolve_arm`        an arm by name ("Puma560", "Panda", "UR5", ...; :data:`ARM_NAMES`)
:func:`make_plant`         a simulated plant by name ("kinematic", "dynamic")
:func:`figure_eights`      the four 9-state eights of the benchmark (:class:`Eight`)
:func:`place_eight`        an eight placed in any arm's workspace (numerical IK, :func:`ik_path`)
:func:`read_via_points`    Cartesian via points from a CSV; :func:`joint_via_points` solves them
:func:`teach`              walk-through teaching: record the states the plant reached
:func:`reproduce`          the closed loop, returns a :class:`ReproductionLog`
:func:`reproduce_dense`    the closed loop at the control rate (1 kHz), per tick or via points
:func:`score_dense`        a control-rate run against the desired dense path
:class:`Supervisor`        the safety rules that stop the loop within a step
:func:`parse_obstacle`     ``floor:z=Z``, ``sphere:X,Y,Z,R``, ``box:...`` specs
files                      :func:`read_log`, :func:`write_log`, :func:`read_joint_state_bag`,
                           :func:`write_joint_state_bag`
figures                    :mod:`vqtam.robot.figures.states` (matplotlib, imported on use)
=========================  =====================================================================

Radians and metres throughout; degrees only in messages, figures and CLI flags.
"""

from .._moved import install as _install_moved
from .files import read_joint_state_bag, read_log, write_joint_state_bag, write_log
from .files.log import ReproductionLog
from .loop.closed import reproduce
from .loop.dense import dense_eight, reproduce_dense
from .loop.dense_score import DenseScore, score_dense
from .loop.teach import teach
from .paths.eights import EIGHT_NAMES, Eight, figure_eights, get_eight
from .paths.ik import UnreachableError, ik_path
from .paths.placement import eight_for, place_eight
from .paths.via_points import joint_via_points, read_via_points
from .plants.arms import ARM_NAMES, ArmUnavailableError, resolve_arm
from .plants.dynamic import CONTROLLERS, DynamicArm, DynamicPuma
from .plants.kinematic import KinematicArm, KinematicPuma
from .plants.kinematics import arm_points, ee_positions, frame_origins, puma560
from .plants.obstacles import OBSTACLE_KINDS, Box, Floor, Obstacle, Sphere, parse_obstacle
from .plants.plant import PLANTS, Measurement, Plant, make_plant
from .plants.rigid_body import perturbed_arm, perturbed_puma560
from .safety.supervisor import STOP_REASONS, Stop, Supervisor

# the flat layout's module names, answered by the modules at their new places
_install_moved(
    "vqtam.robot",
    {
        "plant": "plants.plant",
        "kinematic": "plants.kinematic",
        "dynamic": "plants.dynamic",
        "rigid_body": "plants.rigid_body",
        "arms": "plants.arms",
        "kinematics": "plants.kinematics",
        "obstacles": "plants.obstacles",
        "mujoco": "plants.mujoco",
        "small_solve": "plants.small_solve",
        "arm_check": "plants.arm_check",
        "arm_geometry": "plants.arm_geometry",
        "time_scaling": "plants.time_scaling",
        "loop_cycle": "loop.cycle",
        "loop_start": "loop.start",
        "loop_end": "loop.end",
        "reference": "loop.reference",
        "watchdog": "loop.watchdog",
        "dense": "loop.dense",
        "dense_per_step": "loop.dense_per_step",
        "dense_via_points": "loop.dense_via_points",
        "dense_score": "loop.dense_score",
        "teach": "loop.teach",
        "signals": "loop.signals",
        "supervisor": "safety.supervisor",
        "rules": "safety.rules",
        "motion_rules": "safety.motion_rules",
        "setpoint_rules": "safety.setpoint_rules",
        "thresholds": "safety.thresholds",
        "collision": "safety.collision",
        "arm_collision": "safety.arm_collision",
        "capsule_kernels": "safety.capsule_kernels",
        "log": "files.log",
        "logfile": "files.logfile",
        "journal": "files.journal",
        "bags": "files.bags",
        "eights": "paths.eights",
        "dense_paths": "paths.dense_paths",
        "placement": "paths.placement",
        "ik": "paths.ik",
        "via_points": "paths.via_points",
        "quintic": "paths.quintic",
        "eights_joints": "paths.eights_joints",
        "analytic_ik": "paths.analytic_ik",
        "figure_parts": "figures.parts",
        "animation": "figures.animation",
    },
)

__all__ = [
    "ARM_NAMES",
    "CONTROLLERS",
    "EIGHT_NAMES",
    "OBSTACLE_KINDS",
    "PLANTS",
    "STOP_REASONS",
    "ArmUnavailableError",
    "Box",
    "DenseScore",
    "DynamicArm",
    "DynamicPuma",
    "Eight",
    "Floor",
    "KinematicArm",
    "KinematicPuma",
    "Measurement",
    "Obstacle",
    "Plant",
    "ReproductionLog",
    "Sphere",
    "Stop",
    "Supervisor",
    "UnreachableError",
    "arm_points",
    "dense_eight",
    "ee_positions",
    "eight_for",
    "figure_eights",
    "frame_origins",
    "get_eight",
    "ik_path",
    "joint_via_points",
    "make_plant",
    "parse_obstacle",
    "perturbed_arm",
    "perturbed_puma560",
    "place_eight",
    "puma560",
    "read_joint_state_bag",
    "read_log",
    "read_via_points",
    "reproduce",
    "reproduce_dense",
    "resolve_arm",
    "score_dense",
    "teach",
    "write_joint_state_bag",
    "write_log",
]
