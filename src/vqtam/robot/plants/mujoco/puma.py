"""The PUMA 560 in MuJoCo under the servo of :mod:`vqtam.robot.plants.mujoco.plant`, and any arm
file.

:class:`MujocoPuma` builds the arm from the toolbox's data
(:func:`~vqtam.robot.plants.mujoco.model.
puma560_model`: geometry, masses, inertias; payload, parameter errors, friction, obstacles)
and the controller's nominal model, and hands both to :class:`~vqtam.robot.plants.mujoco.plant.
MujocoPlant`; :func:`plant_from_file` does the same for a URDF or MJCF file.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from ...._validation import check_real
from .model import ENCODER_COUNTS_PER_REV, PUMA_TORQUE_LIMITS, load_model_file, puma560_model
from .plant import MujocoPlant

__all__ = ["MujocoPuma", "plant_from_file"]


@functools.lru_cache(maxsize=32)
def _cached_puma(key: tuple) -> Any:
    return puma560_model(**dict(key))


class MujocoPuma(MujocoPlant):
    """The PUMA 560 in MuJoCo (:func:`~vqtam.robot.plants.mujoco.model.puma560_spec`) under its
    servo.

    Parameters
    ----------
    payload_kg : float, default=0.0
        Payload body at the flange, kg (unknown to the controller).
    mass_error_pct, inertia_error_pct : float, default=0.0
        Error of the real arm's link masses / inertias against the controller's model, percent.
    friction : bool, default=False
        Joint damping and Coulomb friction (the toolbox's B, Tc; not compensated).
    torque_scale : float, default=1.0
        Torque limits as a fraction of the published maxima :data:`PUMA_TORQUE_LIMITS`
        (Armstrong, Khatib and Burdick 1986).
    obstacles : sequence of Obstacle or spec strings, default=()
        ``floor``, ``sphere``, ``box`` (:mod:`vqtam.robot.plants.obstacles`), as MuJoCo geoms.
    clearance : float, default=0.05
        Metres: an arm-obstacle distance below it stops the arm (checked every physics step).
    bandwidth, damping : float, default=30.0, 1.0
        Servo natural frequency (rad/s) and damping ratio: Kp = w^2, Kd = 2 z w.
    settle_time : float, default=1.0
        Simulated seconds per command.
    move_fraction : float, default=0.7
        Part of ``settle_time`` during which the reference moves.
    encoder_noise_counts : float, default=0.5
        Standard deviation of the encoder noise, counts (1000 counts per motor turn,
        :data:`ENCODER_COUNTS_PER_REV`, through the gears: about 0.005 deg per count).
    velocity_cutoff_hz : float, default=100.0
        Low-pass filter of the differentiated encoder signal.
    max_following_error_deg : float or None, default=1.5
        Following-error trip at the end of each command (None: off). Measured on the four
        eights at 1 s per setpoint, largest joint error: 1.03 deg with 5 kg, 0.47 deg with
        friction, 0.11 deg with +20 % link masses, 2.03-2.04 deg with 10 kg (gravity the
        servo does not know, no saturation); 1.5 deg lies half-way.
    q0 : array_like, shape (6,), optional
        Initial joints, radians; default the toolbox's ``qn``.
    payload_position : array_like, shape (3,), optional
        Payload centre in DH frame 6, metres (default the flange).
    dt : float, default=1e-3
        Physics and control step, seconds (1 kHz).
    random_state : None, int or Generator, default=0
        Encoder noise.
    record : bool, default=False
        Keep the joint angles of every physics step in :attr:`trace`.
    robot : str or toolbox robot, optional
        Only the PUMA 560 (``make_plant(..., robot=)`` passes it); another arm is an error
        that points to :func:`plant_from_file`.

    Attributes
    ----------
    sim_time, wall_time, realtime_factor
        Simulated and wall seconds so far.
    saturated_steps, n_steps : int
        Physics steps with a motor at its torque limit, and all physics steps.
    min_distance : float
        Smallest arm-obstacle distance seen within the clearance, metres (inf: none).
    """

    def __init__(
        self,
        payload_kg: float = 0.0,
        mass_error_pct: float = 0.0,
        inertia_error_pct: float = 0.0,
        friction: bool = False,
        torque_scale: float = 1.0,
        obstacles=(),
        clearance: float = 0.05,
        bandwidth: float = 30.0,
        damping: float = 1.0,
        settle_time: float = 1.0,
        move_fraction: float = 0.7,
        encoder_noise_counts: float = 0.5,
        velocity_cutoff_hz: float = 100.0,
        max_following_error_deg: float | None = 1.5,
        q0=None,
        payload_position=None,
        dt: float = 1e-3,
        random_state: Any = 0,
        record: bool = False,
        robot: Any = None,
    ) -> None:
        from ..kinematics import puma560
        from ..obstacles import parse_obstacle

        if robot is not None and not _is_puma(robot):
            name = robot if isinstance(robot, str) else getattr(robot, "name", type(robot))
            raise ValueError(
                f"the MuJoCo plant builds the PUMA 560 only, got robot {name!r}; simulate "
                "another arm from its URDF or MJCF file (plant_from_file, --robot-file)"
            )

        self.payload_kg = check_real(payload_kg, "payload_kg", low=0.0)
        self.mass_error_pct = float(mass_error_pct)
        self.inertia_error_pct = float(inertia_error_pct)
        self.friction = bool(friction)
        self.torque_scale = check_real(torque_scale, "torque_scale", low=0.0, low_open=True)
        if isinstance(obstacles, str):
            obstacles = [obstacles]
        self.obstacles = tuple(str(parse_obstacle(o)) for o in obstacles)
        clearance = check_real(clearance, "clearance", low=0.0)
        dt = check_real(dt, "dt", low=0.0, low_open=True)
        tau = tuple(float(t) * self.torque_scale for t in PUMA_TORQUE_LIMITS)
        pos = None if payload_position is None else tuple(map(float, payload_position))
        arm = _cached_puma(
            (
                ("payload_kg", self.payload_kg),
                ("payload_position", pos),
                ("mass_error_pct", self.mass_error_pct),
                ("inertia_error_pct", self.inertia_error_pct),
                ("friction", self.friction),
                ("torque_limits", tau),
                ("obstacles", self.obstacles),
                ("clearance", clearance),
                ("dt", dt),
            )
        )
        nominal = _cached_puma((("dt", dt), ("geometry", False)))
        robot = puma560()
        gears = np.array([abs(link.G) for link in robot.links])
        super().__init__(
            _copy(arm),
            _copy(nominal),
            tau,
            counts_per_rad=ENCODER_COUNTS_PER_REV * gears / (2 * np.pi),
            robot=robot,
            bandwidth=bandwidth,
            damping=damping,
            settle_time=settle_time,
            move_fraction=move_fraction,
            encoder_noise_counts=encoder_noise_counts,
            velocity_cutoff_hz=velocity_cutoff_hz,
            max_following_error_deg=max_following_error_deg,
            q0=np.asarray(robot.qn) if q0 is None else q0,
            random_state=random_state,
            record=record,
        )

    def __repr__(self) -> str:
        return (
            f"MujocoPuma(payload_kg={self.payload_kg!r}, mass_error_pct={self.mass_error_pct!r}, "
            f"friction={self.friction!r}, torque_scale={self.torque_scale!r}, "
            f"obstacles={list(self.obstacles)!r}, settle_time={self.settle_time!r})"
        )


def _is_puma(robot: Any) -> bool:
    if isinstance(robot, str):
        from ..arms import arm_name

        return arm_name(robot) == "Puma560"
    return "puma" in str(getattr(robot, "name", "")).lower().replace(" ", "")


def _copy(model: Any) -> Any:
    import copy

    return copy.copy(model)


def plant_from_file(path, *, package_path=(), **params: Any) -> MujocoPlant:
    """A :class:`MujocoPlant` for the arm of a URDF or MJCF file (its own model as nominal).

    An MJCF file's actuators must be one torque motor per joint; a file without actuators (a
    URDF) gets one per joint. Encoders: ``counts_per_rev`` (counts per joint revolution, on
    the joint: a file gives no gears) quantises every joint as the PUMA's encoders do, with
    ``encoder_noise_counts`` (default 0.5) of Gaussian noise before rounding; without it the
    joints are read exactly and a noise is refused (``ValueError``). ``torque_limits`` (N m
    per joint) clip the servo: ``"auto"``
    (default) the file's (:func:`~vqtam.robot.plants.mujoco.file_limits.file_torque_limits`: a
    URDF's ``effort``, an MJCF's actuator ranges), refused in one line when missing or a
    placeholder (rtb-data's URDFs say ``effort="0"``); explicit values; or None, no limits;
    ``obstacles`` (specs or :class:`~vqtam.robot.plants.obstacles.Obstacle`) and ``clearance`` (m)
    are added as for :class:`MujocoPuma`; the other keyword arguments are
    :class:`MujocoPlant`'s. The file is loaded by
    :func:`~vqtam.robot.plants.mujoco.model.load_model_file` (one-line errors; ``package://`` paths
    resolved from ``package_path`` and the file's folders). Every joint must have a range in
    the file (an MJCF hinge without one would get [0, 0]): a joint without one is refused in
    one line naming it. A URDF's arm also gets its toolbox model (``robot``: the supervisor's
    collision checks, the log's end-effector path, the figures) and its collision geometry:
    the capsules of :func:`~vqtam.robot.plants.file_geometry.urdf_geometry` that cover the
    file's ``<collision>`` geoms, the same in the supervisor and in the MuJoCo scene
    (:func:`~vqtam.robot.plants.mujoco.file_scene.use_capsules`; self-collision pairs
    included). An MJCF arm that is a serial chain of hinges gets the same from its body tree
    (:func:`~vqtam.robot.plants.mujoco.file_robot.mjcf_robot`) and its collision geoms
    (:func:`~vqtam.robot.plants.mujoco.file_geoms.mjcf_geometry`); another MJCF (a slide or
    ball joint, a tree) runs without a toolbox model: MuJoCo collides its geoms as the file
    sets them, and the supervisor has no geometry for it.

    The plant's ``robot_name`` is the file's model name, ``joint_names`` its joints'.
    """
    import mujoco

    spec = load_model_file(path, package_path)
    cpr, noise = _encoders(params.pop("counts_per_rev", None), params)
    limits = params.pop("torque_limits", "auto")
    obstacles = params.pop("obstacles", ())
    clearance = check_real(params.pop("clearance", 0.05), "clearance", low=0.0)
    robot = params.pop("robot", None)
    if robot is None and Path(path).suffix.lower() == ".urdf":
        from .packages import toolbox_robot

        try:
            robot = toolbox_robot(path, package_path)
        except Exception:  # kinematics the toolbox cannot read: run without them
            robot = None
        if robot is not None and robot.n != len(spec.joints):
            robot = None
    elif robot is None:  # an MJCF: the toolbox model of its body tree (file_robot)
        from .file_robot import mjcf_robot, name_bodies

        name_bodies(spec)  # the names the model's links and the capsules' bodies share
        try:
            robot = mjcf_robot(path, package_path)
        except ValueError:  # no serial chain of hinges: run without kinematics
            robot = None
    if robot is not None and getattr(robot, "_vqtam_file", None):
        from ..arm_geometry import arm_geometry
        from .file_scene import use_capsules

        use_capsules(spec, robot, arm_geometry(robot))  # the supervisor's capsules
    if obstacles:
        from .geoms import add_obstacles

        add_obstacles(spec, obstacles, clearance)
    added = not spec.actuators
    if added:  # one torque motor per joint (gain 1, gear 1)
        for j in spec.joints:
            act = spec.add_actuator(name=f"motor_{j.name}", target=j.name)
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gainprm[0] = 1.0
    model = spec.compile()
    names = _check_ranges(model, path)
    limits = _file_limits(limits, path, model, names, str(spec.modelname or Path(path).stem))
    if added and np.all(np.isfinite(limits)):  # MuJoCo clamps the motors' ctrl there
        model.actuator_ctrllimited[:] = 1
        model.actuator_ctrlrange[:] = np.stack([-limits, limits], axis=1)
    nominal = load_model_file(path, package_path)  # the controller's: no obstacles
    if not nominal.actuators:
        for j in nominal.joints:
            act = nominal.add_actuator(name=f"motor_{j.name}", target=j.name)
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gainprm[0] = 1.0
    plant = MujocoPlant(
        model,
        nominal.compile(),
        limits,
        counts_per_rad=None if cpr is None else np.full(model.nu, cpr / (2 * np.pi)),
        robot=robot,
        encoder_noise_counts=noise,
        **params,
    )
    plant.robot_name = str(spec.modelname or Path(path).stem)
    plant.joint_names = names
    plant.robot_file = str(Path(path))
    return plant


def _file_limits(spec: Any, path, model: Any, names: list[str], name: str) -> np.ndarray:
    """The torque limits of a file's arm, N m (inf: none, ``torque_limits=None``)."""
    from ..torque_limits import checked_model_limits, resolve_torque_limits
    from .file_limits import file_torque_limits

    if spec is None:
        return np.full(len(names), np.inf)
    if isinstance(spec, str) and spec == "auto":
        return checked_model_limits(*file_torque_limits(path, model, names), name)
    return resolve_torque_limits(spec, None, name, len(names))


def _encoders(counts_per_rev, params: dict) -> tuple[float | None, float]:
    """(counts per joint revolution or None, noise in counts) of a file arm's encoders.

    A file says nothing of its encoders: without ``counts_per_rev`` the joints are read
    exactly, and an encoder noise in counts (which has no size then) is refused.
    """
    noise = params.pop("encoder_noise_counts", None)
    if counts_per_rev is None:
        if noise:
            raise ValueError(
                f"encoder_noise_counts={noise!r} needs counts_per_rev (the file gives no "
                "encoder resolution); give both, or neither for exact joint readings"
            )
        return None, 0.0
    cpr = check_real(counts_per_rev, "counts_per_rev", low=0.0, low_open=True)
    return cpr, 0.5 if noise is None else check_real(noise, "encoder_noise_counts", low=0.0)


def _check_ranges(model: Any, path) -> list[str]:
    """The joints' names; a joint without a range in the file is refused (ValueError)."""
    import mujoco

    names = []
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint {j + 1}"
        lo, hi = model.jnt_range[j]
        if not model.jnt_limited[j] or not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(
                f"model file {Path(path).name}: joint {name!r} has no range (limited="
                f"{bool(model.jnt_limited[j])}, range [{lo:g}, {hi:g}]); give it "
                'range="LOWER UPPER" in the file: the supervisor needs its limits'
            )
        names.append(name)
    return names
