r"""MuJoCo models: the PUMA 560 built in code from the toolbox's data, and robots from files.

:func:`puma560_spec` builds the PUMA 560 with MuJoCo's ``MjSpec`` from roboticstoolbox-python's
``rtb.models.DH.Puma560`` (Corke and Armstrong-Hélouvry's parameters), so that the MuJoCo arm
and the toolbox's arm are one arm:

- **kinematics**: one body per standard-DH link; body i sits in DH frame i-1 and turns about its
  z axis (the joint); the fixed part Tz(d) Tx(a) Rx(alpha) of link i is folded into the pose of
  body i+1 and into the placement of link i's inertia and geometry;
- **dynamics**: each link's mass, centre of mass ``r`` and inertia ``I`` (about the centre of
  mass, in the DH link frame), rotated into the body frame; the motor inertia reflected through
  the gears, ``Jm G^2``, as the joint's ``armature`` (what the toolbox's ``rne`` adds);
  friction from the same links: viscous ``B G^2`` as joint ``damping``, Coulomb as
  ``frictionloss`` (the mean of the toolbox's two directions, ``|Tc| |G|``; MuJoCo's is
  symmetric). Link 1's mass is zero in the toolbox and its inertia acts about the joint axis
  only (0.35 kg m^2); MuJoCo needs a physical inertia, so the two axes that cannot move get half
  of it each, which changes no joint torque (link 1 only turns about the fixed base axis);
- **geometry**: the link meshes rtb-data ships with the toolbox's DH PUMA
  (``meshes/UNIMATE/puma560/link{0..6}.stl``, in the DH link frames) as visual geoms; the
  collision geoms are the capsules of :func:`vqtam.robot.plants.arm_geometry.arm_geometry` that
  contain them (the supervisor's collision model), and its self-collision pairs (non-adjacent
  links) as explicit ``<pair>`` contacts (:func:`~vqtam.robot.plants.mujoco.geoms.
  add_self_pairs`). The
  ``unimation_puma560_description`` package's ``puma_link*.stl`` (in inches) are placed by a
  URDF whose joint frames do not follow the DH frames (no choice of joint signs and 90-degree
  offsets brings link 3 within 4 cm), so that URDF is not used.

The two models' inverse dynamics are compared in the tests (``mj_inverse`` against the
toolbox's ``rne``) at random states.

Obstacles (:mod:`vqtam.robot.plants.obstacles`) become world geoms that only the arm's geoms
collide
with (MuJoCo's ``contype``/``conaffinity``), with ``margin = gap = clearance``: MuJoCo then
reports every arm-obstacle pair closer than the clearance as a contact (with its distance)
while pushing only on a real penetration.

The parts (meshes, obstacles, payload) are :mod:`vqtam.robot.plants.mujoco.geoms`'s; this module
assembles the arm and compiles it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ...._validation import check_real
from ..arm_geometry import arm_geometry
from .geoms import (
    ARM_GROUP,
    OBSTACLE_GROUP,
    _add_mesh,
    _mujoco,
    _quat,
    add_capsules,
    add_obstacles,
    add_payload,
    add_self_pairs,
    read_stl,
)

__all__ = [
    "ARM_GROUP",
    "ENCODER_COUNTS_PER_REV",
    "OBSTACLE_GROUP",
    "PUMA_TORQUE_LIMITS",
    "load_model_file",
    "puma560_model",
    "puma560_spec",
    "write_mjcf",
]

#: Maximum joint torques of the PUMA 560, N m, joints 1-6: Armstrong, Khatib and Burdick, "The
#: explicit dynamic model and inertial parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986,
#: pp. 510-518 (the table of maximum torques, as quoted throughout the time-optimal control
#: literature).
PUMA_TORQUE_LIMITS = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)

#: Counts per motor revolution of the PUMA 560's incremental encoders (250 lines read in
#: quadrature). Through the gear ratios G of Corke and Armstrong-Hélouvry, "A search for
#: consensus among model parameters reported for the PUMA 560 robot", Proc. IEEE ICRA 1994
#: (the toolbox's ``G``), this gives 1000 |G| / 360 counts per joint degree: 173.9 for joint 1,
#: 149.2 for joint 3, 211.2 for joint 4, 199.8 for joint 5, the figures used by Unimate
#: controller interfaces.
ENCODER_COUNTS_PER_REV = 1000

#: Distance from the wrist centre (the toolbox's tool point) to the PUMA 560's tool flange along
#: the last joint axis, metres (Corke and Armstrong-Hélouvry 1994, d6 = 56.25 mm).
FLANGE_OFFSET = 0.05625


def _mesh_dir() -> Path:
    from roboticstoolbox.tools.data import rtb_path_to_datafile  # the rtb-data package

    return Path(rtb_path_to_datafile("meshes/UNIMATE/puma560"))


def _dh_fixed(link: Any) -> np.ndarray:
    """Tz(d) Tx(a) Rx(alpha) of a standard-DH link, shape (4, 4)."""
    ca, sa = np.cos(link.alpha), np.sin(link.alpha)
    return np.array(
        [[1.0, 0.0, 0.0, link.a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, link.d], [0, 0, 0, 1.0]]
    )


def puma560_spec(
    payload_kg: float = 0.0,
    payload_position=None,
    mass_error_pct: float = 0.0,
    inertia_error_pct: float = 0.0,
    friction: bool = False,
    torque_limits=PUMA_TORQUE_LIMITS,
    obstacles=(),
    clearance: float = 0.05,
    dt: float = 1e-3,
    geometry: bool = True,
) -> Any:
    """The PUMA 560 as a ``mujoco.MjSpec`` (see the module docstring).

    Parameters
    ----------
    payload_kg : float, default=0.0
        Mass of a payload body at the flange, kg (0: none).
    payload_position : array_like, shape (3,), optional
        Where the payload's centre sits in DH frame 6, metres; default the tool flange
        (``FLANGE_OFFSET`` along z6).
    mass_error_pct, inertia_error_pct : float, default=0.0
        Every link's mass / inertia tensor scaled by (1 + pct / 100).
    friction : bool, default=False
        Joint damping and Coulomb friction from the toolbox's ``B``, ``Tc`` and ``G``.
    torque_limits : array_like, shape (6,), default=PUMA_TORQUE_LIMITS
        Actuator torque limits, N m.
    obstacles : sequence of Obstacle or spec strings
    clearance : float, default=0.05
        Distance, metres, below which an arm-obstacle pair is reported as a contact.
    dt : float, default=1e-3
        Physics time step, seconds.
    geometry : bool, default=True
        Add the link meshes (False: a model for dynamics only, e.g. the controller's).

    Returns
    -------
    mujoco.MjSpec
    """
    mj = _mujoco()
    from ..kinematics import new_puma560

    robot = new_puma560()
    fm = 1.0 + check_real(mass_error_pct, "mass_error_pct", low=-100.0, low_open=True) / 100.0
    fi = 1.0 + check_real(inertia_error_pct, "inertia_error_pct", low=-100.0, low_open=True) / 100
    tau = np.broadcast_to(np.asarray(torque_limits, dtype=float), (6,))
    if not np.all(np.isfinite(tau)) or np.any(tau <= 0):
        raise ValueError(f"torque_limits must be 6 positive torques (N m), got {torque_limits!r}")

    spec = mj.MjSpec()
    spec.modelname = "puma560"
    spec.compiler.inertiafromgeom = mj.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    spec.compiler.degree = False  # joint ranges in radians
    spec.option.timestep = float(dt)
    spec.option.gravity = np.asarray(robot.gravity, dtype=float)
    # link 1 hangs from the world body: its contacts with world obstacles must count
    spec.option.disableflags |= int(mj.mjtDisableBit.mjDSBL_FILTERPARENT)
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST  # as MuJoCo Menagerie

    meshes = _mesh_dir() if geometry else None
    if geometry:
        base = read_stl(meshes / "link0.stl")
        _add_mesh(spec, spec.worldbody, "link0", base, np.eye(4))  # the pedestal, on z = 0
        caps = arm_geometry(robot)  # the collision capsules the supervisor checks too
        add_capsules(spec.worldbody, caps, 0, np.eye(4), moving=False)  # it never moves

    # for rendering only: a light and a ground plane that collides with nothing
    spec.worldbody.add_light(name="sun", pos=[0.5, -1.0, 3.0], dir=[-0.2, 0.3, -1.0])
    spec.worldbody.add_geom(
        name="ground",
        type=mj.mjtGeom.mjGEOM_PLANE,
        size=[2.0, 2.0, 0.05],
        rgba=(0.85, 0.85, 0.8, 1.0),
        contype=0,
        conaffinity=0,
    )
    parent = spec.worldbody
    T_parent = np.eye(4)  # pose of the next body in its parent body's frame
    for i, link in enumerate(robot.links):
        body = parent.add_body(
            name=f"link{i + 1}", pos=T_parent[:3, 3], quat=_quat(T_parent[:3, :3])
        )
        G = float(link.G)
        joint = body.add_joint(
            name=f"joint{i + 1}",
            type=mj.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0],
            range=np.asarray(link.qlim, dtype=float),
            armature=float(link.Jm) * G * G,
        )
        if friction:
            joint.damping = [float(link.B) * G * G, 0.0, 0.0]  # linear (viscous) term
            joint.frictionloss = float(np.mean(np.abs(link.Tc))) * abs(G)
        F = _dh_fixed(link)  # DH frame i in body i's frame
        R = F[:3, :3]
        m = float(link.m) * fm
        inertia = np.asarray(link.I, dtype=float) * fi
        if i == 0 and m == 0.0:
            # only the inertia about the joint axis (y1) acts; balance the other two axes
            iy = inertia[1, 1]
            inertia = np.diag([iy / 2, iy, iy / 2])
            m = 1e-9  # at the joint origin: no torque on any joint
        body.mass = max(m, 1e-9)
        body.ipos = (R @ np.asarray(link.r, dtype=float) + F[:3, 3]).tolist()
        Ib = R @ inertia @ R.T
        body.fullinertia = _full(_physical(Ib))
        body.userdata = _full(Ib)  # the toolbox's own tensor, restored by puma560_model
        body.explicitinertial = True
        if geometry:
            _add_mesh(spec, body, f"link{i + 1}", read_stl(meshes / f"link{i + 1}.stl"), F)
            add_capsules(body, caps, i + 1, F)
        if i == len(robot.links) - 1:
            flange = body
            site_pos = F @ np.array([0.0, 0.0, FLANGE_OFFSET, 1.0])
            flange.add_site(name="flange", pos=site_pos[:3], quat=_quat(R))
            if payload_kg:
                pos = (
                    np.array([0.0, 0.0, FLANGE_OFFSET])
                    if payload_position is None
                    else np.asarray(payload_position, dtype=float)
                )
                add_payload(spec, flange, float(payload_kg), (F @ np.append(pos, 1.0))[:3])
        act = spec.add_actuator(name=f"motor{i + 1}", target=f"joint{i + 1}")
        act.trntype = mj.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = 1.0
        act.ctrlrange = [-tau[i], tau[i]]
        act.ctrllimited = True
        act.forcerange = [-tau[i], tau[i]]
        act.forcelimited = True
        parent, T_parent = body, F
    for i in range(1, len(robot.links)):  # adjacent links never collide (they share a joint)
        spec.add_exclude(bodyname1=f"link{i}", bodyname2=f"link{i + 1}")
    if geometry:  # self-collision: the supervisor's pairs of non-adjacent links' capsules
        add_self_pairs(spec, caps)
    if obstacles:
        add_obstacles(spec, obstacles, float(clearance))
    return spec


def _full(I: np.ndarray) -> list[float]:
    return [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


def _physical(I: np.ndarray) -> np.ndarray:
    """``I`` with its principal moments raised just enough to satisfy A + B >= C.

    The toolbox's link 3 (0.066, 0.086, 0.0125 kg m^2) violates it, which no mass
    distribution can; MuJoCo's compiler refuses such a body, so the spec carries this physical
    neighbour and :func:`puma560_model` writes the toolbox's tensor into the compiled model.
    """
    w, V = np.linalg.eigh(I)
    deficit = w[2] - (w[0] + w[1])
    if deficit > 0:
        w = w.copy()
        w[0] += deficit + 1e-9
    return (V * w) @ V.T


def _restore_inertias(model: Any) -> None:
    """Write each body's exact inertia (``body_user``: xx, yy, zz, xy, xz, yz) into ``model``."""
    mj = _mujoco()
    if model.nuser_body < 6:
        return
    for b in range(1, model.nbody):
        u = model.body_user[b, :6]
        if not np.any(u):
            continue
        I = np.array([[u[0], u[3], u[4]], [u[3], u[1], u[5]], [u[4], u[5], u[2]]])
        w, V = np.linalg.eigh(I)
        if np.linalg.det(V) < 0:
            V[:, 0] = -V[:, 0]
        model.body_inertia[b] = w
        model.body_iquat[b] = _quat(V)
    data = mj.MjData(model)
    mj.mj_setConst(model, data)


def puma560_model(**params: Any) -> Any:
    """:func:`puma560_spec` compiled, with the toolbox's exact link inertias.

    Returns
    -------
    mujoco.MjModel
    """
    spec = puma560_spec(**params)
    model = spec.compile()
    _restore_inertias(model)
    return model


def write_mjcf(path, **params: Any) -> Path:
    """Write the MuJoCo PUMA 560 the plant simulates as an MJCF file a viewer can open.

    ``params`` are :func:`puma560_spec`'s (payload, friction, obstacles, ...); the meshes are
    written inline, so the file needs nothing beside it. Open it with MuJoCo's viewer
    (``python -m mujoco.viewer --mjcf FILE``) or ``mujoco.MjModel.from_xml_path``. Written
    atomically (a temporary file, then a rename).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import os
    import tempfile

    out = Path(path)
    if out.suffix.lower() not in (".xml", ".mjcf"):
        raise ValueError(f"the MJCF file must end in .xml or .mjcf, got {str(out)!r}")
    spec = puma560_spec(**params)
    spec.compile()
    text = spec.to_xml()
    fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # a file for people: the usual permissions, not 0600
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def load_model_file(path, package_path=()) -> Any:
    """A ``mujoco.MjSpec`` from a URDF or MJCF file.

    ``package://`` paths are resolved first (:func:`~vqtam.robot.plants.mujoco.packages.
    resolve_packages`: ``package_path``, then the file's folders).

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        One line: the file's name and MuJoCo's reason (a malformed file, a missing mesh, a
        moving body without mass or inertia, ...).
    """
    mj = _mujoco()
    p = Path(path)
    if p.suffix.lower() not in (".urdf", ".xml", ".mjcf"):
        raise ValueError(f"model file {p} must be a URDF (.urdf) or MJCF (.xml) file")
    if not p.is_file():
        raise FileNotFoundError(f"model file {p} does not exist")
    try:
        text = p.read_text(errors="replace")
        if "package://" in text:
            from .packages import resolve_packages

            spec = mj.MjSpec.from_string(resolve_packages(p, package_path))
        else:
            spec = mj.MjSpec.from_file(str(p))
        spec.compile()  # surfaces missing meshes and massless bodies now, not mid-run
    except ValueError as exc:
        reason = " ".join(str(exc).replace("Error:", "").split())
        raise ValueError(f"cannot load model file {p}: {reason}") from None
    return spec
