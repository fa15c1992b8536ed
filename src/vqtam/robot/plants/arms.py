"""Arm models by name: turn ``"Panda"``, ``"urdf:LBR"`` or a toolbox robot into a toolbox robot.

Every plant, trajectory and figure of :mod:`vqtam.robot` takes its arm through
:func:`resolve_arm`, so one name means one model everywhere and a bad name gives one clear
error. Two kinds of names, matched without regard to case:

- ``"Puma560"``, ``"Panda"``, ``"UR5"``, ...: the toolbox's standard-DH models
  (``roboticstoolbox.models.DH``), built from parameters in code, so they never need a file or
  the network; the Puma560, Panda, UR3/5/10 models carry plausible dynamic parameters too
  (:func:`vqtam.robot.plants.arm_check.check_dynamics`: the Stanford and IRB140 ones are refused);
- ``"urdf:Puma560"``, ``"urdf:Panda"``, ``"urdf:LBR"``: the toolbox's URDF models whose
  description ships with ``rtb-data`` (read from the installed package, offline). The toolbox's
  UR and Kinova URDF models fetch their description from the network on first use; they are
  refused with a line that names the DH model to use instead.

A toolbox robot object (``DHRobot`` or URDF-based ``Robot``) is accepted as it is.

Errors: an unknown name raises :class:`ValueError` listing the valid names; a model that cannot
be built raises :class:`ArmUnavailableError` (a ``ValueError``), one line saying why. The CLI
prints either as one line and exits with status 2.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

__all__ = [
    "ARM_NAMES",
    "ArmUnavailableError",
    "arm_name",
    "joint_limits",
    "nominal_pose",
    "resolve_arm",
]

#: Standard-DH models of ``roboticstoolbox.models.DH`` with 6 or 7 joints: name -> what it is.
DH_ARMS: dict[str, str] = {
    "Puma560": "Unimation PUMA 560, 6 joints (kinematics, limits and dynamics)",
    "Panda": "Franka Emika Panda, 7 joints (kinematics, limits and dynamics)",
    "UR3": "Universal Robots UR3, 6 joints (kinematics, masses)",
    "UR5": "Universal Robots UR5, 6 joints (kinematics, masses)",
    "UR10": "Universal Robots UR10, 6 joints (kinematics, masses, inertias)",
    "KR5": "KUKA KR5, 6 joints (kinematics, limits)",
    "IRB140": "ABB IRB 140, 6 joints (kinematics, limits)",
    "LWR4": "KUKA LWR 4, 7 joints (kinematics, limits)",
    "Stanford": "Stanford arm, 6 joints, joint 3 prismatic (kinematics; its dynamic "
    "parameters are refused: link 2's centre of mass 1.05 m from a 0.15 m link)",
    "Mico": "Kinova Mico, 6 joints (kinematics)",
    "Jaco": "Kinova Jaco, 6 joints (kinematics)",
    "Sawyer": "Rethink Sawyer, 7 joints (kinematics)",
}

#: URDF models whose description ships with rtb-data (offline): name -> what it is.
URDF_ARMS: dict[str, str] = {
    "Puma560": "PUMA 560 from rtb-data's unimation_puma560_description (no inertials)",
    "Panda": "Franka Panda from rtb-data's qut_frankie_description",
    "LBR": "KUKA LBR iiwa 14 R820, 7 joints, from rtb-data's kuka_description",
}

#: URDF models of the toolbox that download their description on first use.
_NETWORK_URDF = {"UR3": "UR3", "UR5": "UR5", "UR10": "UR10", "KinovaGen3": None}

_URDF_PREFIX = "urdf:"

#: Every name :func:`resolve_arm` accepts.
ARM_NAMES: tuple[str, ...] = (*DH_ARMS, *(_URDF_PREFIX + n for n in URDF_ARMS))

#: Working poses for models whose named poses sit on a joint limit or a singularity (degrees):
#: the UR models' ``qr`` has joint 1 at its 180 deg limit and ``qz`` is stretched out, so the
#: usual UR "home" (elbow up, tool pointing down) is used.
_WORK_POSES_DEG: dict[str, tuple[float, ...]] = {
    "UR3": (0.0, -90.0, 90.0, -90.0, -90.0, 0.0),
    "UR5": (0.0, -90.0, 90.0, -90.0, -90.0, 0.0),
    "UR10": (0.0, -90.0, 90.0, -90.0, -90.0, 0.0),
}

_ALIASES = {"puma": "Puma560", "puma 560": "Puma560", "puma_560": "Puma560"}


class ArmUnavailableError(ValueError):
    """A known arm model that cannot be built here (needs the network, or a file is missing)."""


def _canonical(name: str) -> tuple[str, str]:
    """(kind, canonical name) of a user-given name; kind is "dh" or "urdf"."""
    text = name.strip()
    low = text.lower()
    kind = "dh"
    if low.startswith(_URDF_PREFIX):
        kind, text, low = "urdf", text[len(_URDF_PREFIX) :].strip(), low[len(_URDF_PREFIX) :]
        low = low.strip()
        table = URDF_ARMS
        for net, dh in _NETWORK_URDF.items():
            if low == net.lower():
                instead = f"; use the DH model {dh!r}" if dh else ""
                raise ArmUnavailableError(
                    f"robot 'urdf:{net}': the toolbox's URDF model downloads its description "
                    f"from the network on first use, which is not available here{instead}"
                )
    else:
        table = DH_ARMS
        low = _ALIASES.get(low, low).lower()
    for known in table:
        if known.lower() == low:
            return kind, known
    raise ValueError(
        f"robot must be one of {', '.join(ARM_NAMES)} (or a roboticstoolbox robot), got {name!r}"
    )


def _build(kind: str, name: str) -> Any:
    try:
        if kind == "dh":
            if name == "Puma560":
                from .kinematics import new_puma560

                return new_puma560()
            from roboticstoolbox.models import DH

            return getattr(DH, name)()
        from roboticstoolbox.models import URDF

        return getattr(URDF, name)()
    except ImportError as exc:
        raise ArmUnavailableError(
            f"robot {name!r}: roboticstoolbox-python is not installed ({exc})"
        ) from None
    except Exception as exc:  # a missing rtb-data file, a xacro error, ...
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        label = _URDF_PREFIX + name if kind == "urdf" else name
        raise ArmUnavailableError(
            f"robot {label!r} cannot be built: {type(exc).__name__}: {first}"
        ) from None


@functools.lru_cache(maxsize=16)
def _shared(kind: str, name: str) -> Any:
    if (kind, name) == ("dh", "Puma560"):
        from .kinematics import puma560

        robot = puma560()  # one shared PUMA for the whole package
    else:
        robot = _build(kind, name)
    _tag(robot, kind, name)
    return robot


def _tag(robot: Any, kind: str, name: str) -> None:
    try:
        robot._vqtam_arm = (_URDF_PREFIX if kind == "urdf" else "") + name
    except AttributeError:  # pragma: no cover - a model with __slots__
        pass


def _check_model(robot: Any) -> Any:
    n = getattr(robot, "n", None)
    if not (hasattr(robot, "fkine") and isinstance(n, (int, np.integer)) and n >= 1):
        raise TypeError(
            "robot must be a name (one of " + ", ".join(ARM_NAMES) + ") or a roboticstoolbox "
            f"robot with joints, got {type(robot).__name__}"
        )
    return robot


def resolve_arm(robot: Any = "Puma560", *, copy: bool = False) -> Any:
    """The toolbox robot for a name or a model.

    Parameters
    ----------
    robot : str or roboticstoolbox robot, default="Puma560"
        One of :data:`ARM_NAMES` (case-insensitive; ``"urdf:"`` selects the rtb-data URDF
        model), or a toolbox robot (``DHRobot`` or ``Robot``), returned as it is.
    copy : bool, default=False
        For a name: a fresh instance, safe to modify (masses, payload). Without it the
        shared instance of the package is returned (read-only use: kinematics).

    Returns
    -------
    roboticstoolbox robot
        With ``n`` joints, ``qlim`` (2, n) and ``fkine``.

    Raises
    ------
    ValueError
        An unknown name (the message lists the valid ones).
    ArmUnavailableError
        A known model that cannot be built here (a ``ValueError`` too).
    TypeError
        Neither a string nor a toolbox robot.

    Examples
    --------
    >>> from vqtam.robot.plants.arms import resolve_arm
    >>> resolve_arm("panda").n
    7
    """
    if isinstance(robot, str):
        kind, name = _canonical(robot)
        if not copy:
            return _shared(kind, name)
        model = _build(kind, name)
        _tag(model, kind, name)
        return model
    if robot is None or isinstance(robot, bytes):
        raise TypeError(
            f"robot must be a name (one of {', '.join(ARM_NAMES)}) or a roboticstoolbox robot, "
            f"got {robot!r}"
        )
    return _check_model(robot)


def arm_name(robot: Any) -> str:
    """The name :func:`resolve_arm` knows a model by (``robot.name`` for a foreign model)."""
    if isinstance(robot, str):
        kind, name = _canonical(robot)
        return (_URDF_PREFIX if kind == "urdf" else "") + name
    tag = getattr(robot, "_vqtam_arm", None)
    return tag if tag else str(getattr(robot, "name", type(robot).__name__))


def joint_limits(robot: Any) -> np.ndarray:
    """Joint limits of a model, shape (2, n), radians (metres for a prismatic joint).

    Unbounded revolute joints (a URDF ``continuous`` joint, or no limits given) get
    [-2 pi, 2 pi], so every setpoint can be checked against finite limits.
    """
    n = int(robot.n)
    qlim = getattr(robot, "qlim", None)
    out = np.tile(np.array([[-2.0 * np.pi], [2.0 * np.pi]]), (1, n))
    if qlim is not None:
        q = np.array(qlim, dtype=float).reshape(2, n)
        ok = np.isfinite(q) & (q[1] > q[0])[None, :]
        out[ok] = q[ok]
    return out


def nominal_pose(robot: Any) -> np.ndarray:
    """A working pose of the model: ``qn`` if it has one, else ``qr``, else ``qz``.

    The UR models get the UR "home" (0, -90, 90, -90, -90, 0) deg instead, since their ``qr``
    has joint 1 on its limit.

    Returns
    -------
    ndarray, shape (n,)
        Radians, clipped to at least 5 deg inside :func:`joint_limits` (the LWR4's ``qz`` has
        joint 4 on its limit).
    """
    work = _WORK_POSES_DEG.get(str(getattr(robot, "_vqtam_arm", "")))
    if work is not None and len(work) == robot.n:
        return np.deg2rad(np.array(work))
    for name in ("qn", "qr", "qz"):
        try:
            q = np.asarray(getattr(robot, name), dtype=float).reshape(-1)
        except (AttributeError, TypeError, ValueError):
            continue
        if q.shape == (robot.n,) and np.all(np.isfinite(q)):
            return _inside(robot, q)
    return _inside(robot, np.zeros(robot.n))


def _inside(robot: Any, q: np.ndarray) -> np.ndarray:
    """``q`` clipped to the limits shrunk by 5 deg (a quarter of a narrower range)."""
    lo, hi = joint_limits(robot)
    margin = np.minimum(np.deg2rad(5.0), (hi - lo) / 4.0)
    return np.clip(q, lo + margin, hi - margin)
