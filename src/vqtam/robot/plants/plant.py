"""The plant interface: what the reproduction loop needs from a robot (the paper's Fig. 2).

A plant is anything that moves a set of joints to a setpoint and reports the joint angles it
measured. The loop in :func:`vqtam.robot.reproduce` only ever calls :meth:`Plant.command`,
:meth:`Plant.read` and, on a stop, :meth:`Plant.hold`; the supervisor reads :attr:`Plant.qlim`
and uses :attr:`Plant.robot` for forward kinematics. Two simulated arms implement it for any
toolbox model (:class:`vqtam.robot.KinematicArm`, :class:`vqtam.robot.DynamicArm`, with the
PUMA 560 presets :class:`vqtam.robot.KinematicPuma`, :class:`vqtam.robot.DynamicPuma`); a real
robot needs a driver class of a few dozen lines (return its toolbox model from ``robot``).

Writing a driver (ROS 2, a vendor SDK)
--------------------------------------
Subclass :class:`Plant` and implement

- ``n_joints`` and ``qlim`` (2, n_joints), radians, from the robot's description;
- ``command(setpoint)``: validate with :meth:`Plant.validate_setpoint`, send the position
  setpoint (e.g. publish a ``trajectory_msgs/JointTrajectory`` or call the SDK's move), and
  return when the controller reports the motion done (or at once, if ``read`` waits);
- ``read(timeout)``: the newest joint measurement as a :class:`Measurement`, with the
  driver's timestamp in seconds (e.g. ``header.stamp`` of the last
  ``sensor_msgs/JointState``), or ``None`` if none arrived within ``timeout`` seconds;
- optionally ``hold(setpoint)`` (default: command it again; a driver may engage brakes) and
  ``close()``.

Optional, for the speed rules (the simulated plants have them): ``planned_peak_speed(q_from,
q_to)`` (rad/s per joint of the motion ``command`` would make), ``limit_speed(qd_max)`` (stretch
every later motion in time so that it stays within ``qd_max`` rad/s and the plant's torque
limits), and readings with ``qd_peak`` / ``error_peak`` (:class:`Measurement`).

Every measurement must carry a timestamp that increases from one fresh measurement to the
next: the supervisor treats a repeated timestamp as interrupted feedback. Angles are radians
in the robot's own joint order.
"""

from __future__ import annotations

import abc
import importlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._validation import check_array, check_choice, describe

__all__ = [
    "ARM_PLANTS",
    "PLANTS",
    "ArmPlant",
    "Measurement",
    "PhysicsPlant",
    "Plant",
    "check_reference",
    "make_plant",
]


@dataclass(frozen=True)
class Measurement:
    """One reading of the joints.

    Attributes
    ----------
    q : ndarray, shape (n_joints,)
        Measured joint angles, radians.
    timestamp : float
        Time of the measurement on the plant's clock, seconds; strictly increasing from one
        fresh measurement to the next.
    qd : ndarray, shape (n_joints,), optional
        Measured joint velocities, rad/s, when the plant has them.
    qd_peak : ndarray, shape (n_joints,), optional
        The largest |joint speed| of every control tick since the previous command began,
        rad/s (the simulated plants; the supervisor's speed rule judges it, so a motion
        faster than the limits between two readings is never unreported).
    error_peak : ndarray, shape (n_joints,), optional
        The largest following error |reference - joint| of those ticks, radians.
    """

    q: np.ndarray
    timestamp: float
    qd: np.ndarray | None = field(default=None)
    qd_peak: np.ndarray | None = field(default=None)
    error_peak: np.ndarray | None = field(default=None)


class Plant(abc.ABC):
    """A robot the reproduction loop can drive (see the module docstring for drivers)."""

    @property
    @abc.abstractmethod
    def n_joints(self) -> int:
        """Number of joints."""

    @property
    @abc.abstractmethod
    def qlim(self) -> np.ndarray:
        """Joint limits, shape (2, n_joints), radians: row 0 lower, row 1 upper."""

    @abc.abstractmethod
    def command(self, setpoint) -> None:
        """Move to ``setpoint`` (n_joints,), radians."""

    @abc.abstractmethod
    def read(self, timeout: float | None = None) -> Measurement | None:
        """The newest measurement, or ``None`` if none arrived within ``timeout`` seconds."""

    def hold(self, setpoint) -> None:
        """Keep the arm at ``setpoint`` after a stop (default: command it again)."""
        self.command(setpoint)

    @property
    def robot(self) -> Any:
        """Toolbox robot model for forward kinematics (default: the PUMA 560 for 6 joints)."""
        if self.n_joints == 6:
            from .kinematics import puma560

            return puma560()
        return None

    def close(self) -> None:  # noqa: B027 - optional hook, not abstract
        """Release the robot (default: nothing to do)."""

    def __enter__(self) -> Plant:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def validate_setpoint(self, setpoint, name: str = "setpoint") -> np.ndarray:
        """Check a setpoint: a finite vector of ``n_joints`` radians inside :attr:`qlim`.

        Returns
        -------
        ndarray of float64, shape (n_joints,), a copy

        Raises
        ------
        TypeError, ValueError
            Naming the parameter, what was received and what is expected.
        """
        if isinstance(setpoint, (str, bytes)) or setpoint is None:
            raise TypeError(
                f"{name} must be an array of {self.n_joints} joint angles (rad), "
                f"got {describe(setpoint)}"
            )
        try:
            sp = np.array(setpoint, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"{name} must be an array of real numbers, got {describe(setpoint)} ({exc})"
            ) from None
        if sp.shape != (self.n_joints,):
            raise ValueError(
                f"{name} must have shape ({self.n_joints},): one angle (rad) per joint; "
                f"got an array of shape {sp.shape}"
            )
        lo, hi = self.qlim
        if (sp >= lo).all() and (sp <= hi).all():  # finite and inside (NaN compares False)
            return sp
        bad = np.flatnonzero(~np.isfinite(sp))
        if bad.size:
            raise ValueError(
                f"{name} must contain only finite values; joint {bad[0] + 1} is {sp[bad[0]]}"
            )
        from .joint_units import format_joint, prismatic_joints

        j = np.flatnonzero((sp < lo) | (sp > hi))[0]
        p = bool(prismatic_joints(self, self.n_joints)[j])
        raise ValueError(
            f"{name} joint {j + 1} = {format_joint(sp[j], p)} is outside its limits "
            f"[{format_joint(lo[j], p, 1)}, {format_joint(hi[j], p, 1)}]"
        )


class ArmPlant(Plant):
    """A simulated plant that knows its arm: ``n_joints``, ``qlim`` and ``robot``, stored once.

    The simulated plants (kinematic, dynamic, MuJoCo) call :meth:`_set_arm` in ``__init__``.
    """

    def _set_arm(self, robot: Any, n_joints: int, qlim: np.ndarray) -> None:
        """Store the arm: its toolbox model (or None), joints and limits (2, n_joints), rad.

        ``qlim`` is kept as given (float64) and made read-only.
        """
        from .joint_units import prismatic_joints

        self._robot = robot
        self._n = int(n_joints)
        self._qlim = qlim
        self._qlim.flags.writeable = False
        self._prismatic = prismatic_joints(robot, self._n)
        self._prismatic.flags.writeable = False

    @property
    def prismatic(self) -> np.ndarray:
        """Which joints are prismatic (metres inside, mm shown), bool (n_joints,), read-only;
        the others are revolute (radians inside, degrees shown)."""
        return self._prismatic

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return self._n

    @property
    def qlim(self) -> np.ndarray:
        """Joint limits, shape (2, n_joints), radians: row 0 lower, row 1 upper (read-only)."""
        return self._qlim

    @property
    def robot(self) -> Any:
        """The toolbox model of the arm (shared when given by name: read-only use), or None."""
        return self._robot


class PhysicsPlant(ArmPlant):
    """A simulated arm whose physics keeps its own clock: ``sim_time`` and ``wall_time`` (s)."""

    sim_time: float
    wall_time: float

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall second (> 1: faster than real time); NaN before a run."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("nan")


def check_reference(plant: Plant, q_ref, qd_ref=None, qdd_ref=None) -> tuple[np.ndarray, ...]:
    """Check a control-rate reference for ``plant.track``: one sample per control tick.

    Parameters
    ----------
    plant : Plant
    q_ref : array_like, shape (n_ticks, n_joints) or (n_joints,)
        Reference joint angles, radians, inside ``plant.qlim``.
    qd_ref, qdd_ref : array_like, same shape as ``q_ref``, optional
        Reference velocities (rad/s) and accelerations (rad/s^2); default zero.

    Returns
    -------
    q, qd, qdd : ndarray, each shape (n_ticks, n_joints)

    Raises
    ------
    ValueError
        A sample outside the joint limits, non-finite, or arrays of mismatched shape.
    """
    nj = plant.n_joints
    fast = _one_sample(q_ref, qd_ref, qdd_ref, nj, plant.qlim)
    if fast is not None:
        return fast
    q = check_array(q_ref, "q_ref", ndim=(1, 2))
    if q.shape[-1] != nj:
        raise ValueError(
            f"q_ref must have shape (n_ticks, {nj}) or ({nj},): joint angles (rad) per "
            f"control tick; got an array of shape {q.shape}"
        )
    q2 = q.reshape(-1, nj)
    lo, hi = plant.qlim
    bad = np.flatnonzero(np.any((q2 < lo) | (q2 > hi), axis=1))
    if bad.size:
        plant.validate_setpoint(q2[bad[0]], f"q_ref row {bad[0]}")
    out = [q2]
    for arr, name in ((qd_ref, "qd_ref"), (qdd_ref, "qdd_ref")):
        if arr is None:
            out.append(np.zeros_like(q2))
            continue
        a = check_array(arr, name, ndim=(1, 2))
        if a.shape != q.shape:
            raise ValueError(
                f"{name} must have the shape of q_ref {q.shape}, got an array of shape {a.shape}"
            )
        out.append(a.reshape(-1, nj))
    return tuple(out)


def _one_sample(q, qd, qdd, nj: int, qlim) -> tuple[np.ndarray, ...] | None:
    """The common case of the dense loop, checked in one pass: one float64 sample per array,
    finite, inside the limits (None: take the general path, which also names the fault)."""
    arrays = (q, qd, qdd)
    if not all(
        isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (nj,) for a in arrays
    ):
        return None
    stacked = np.vstack(arrays)
    lo, hi = qlim
    if not (np.isfinite(stacked).all() and (q >= lo).all() and (q <= hi).all()):
        return None
    return stacked[0:1], stacked[1:2], stacked[2:3]


#: Simulated plants by name (CLI ``--plant``): name -> "module:Class" (the PUMA 560 presets).
PLANTS: dict[str, str] = {
    "kinematic": "vqtam.robot.plants.kinematic:KinematicPuma",
    "dynamic": "vqtam.robot.plants.dynamic:DynamicPuma",
    "mujoco": "vqtam.robot.plants.mujoco.puma:MujocoPuma",
}

#: The same plants for any arm (a ``robot`` argument first): name -> "module:Class".
ARM_PLANTS: dict[str, str] = {
    "kinematic": "vqtam.robot.plants.kinematic:KinematicArm",
    "dynamic": "vqtam.robot.plants.dynamic:DynamicArm",
}


def make_plant(name: str, robot: Any = None, **params: Any) -> Plant:
    """Build a simulated plant by name.

    Parameters
    ----------
    name : {"kinematic", "dynamic", "mujoco"}
        :class:`~vqtam.robot.KinematicArm`, :class:`~vqtam.robot.DynamicArm` or
        :class:`~vqtam.robot.plants.mujoco.MujocoPuma` (the PUMA 560 only).
    robot : str or roboticstoolbox robot, optional
        The arm (:func:`vqtam.robot.plants.arms.resolve_arm`); default, or ``"Puma560"``, the PUMA
        560 presets :class:`~vqtam.robot.KinematicPuma` / :class:`~vqtam.robot.DynamicPuma`.
        A plant of :data:`PLANTS` without an entry in :data:`ARM_PLANTS` gets it as the
        keyword ``robot=``.
    **params
        Passed to the class.

    Returns
    -------
    Plant
    """
    check_choice(name, "plant", PLANTS)
    if robot is None or (isinstance(robot, str) and _is_puma(robot)):
        module, attr = PLANTS[name].split(":")
        return getattr(importlib.import_module(module), attr)(**params)
    if name not in ARM_PLANTS:  # a plant registered for one arm only: it judges the robot
        module, attr = PLANTS[name].split(":")
        return getattr(importlib.import_module(module), attr)(robot=robot, **params)
    module, attr = ARM_PLANTS[name].split(":")
    return getattr(importlib.import_module(module), attr)(robot, **params)


def _is_puma(name: str) -> bool:
    from .arms import arm_name

    return arm_name(name) == "Puma560"
