r"""The dynamic plant's joint controllers and their default gains (1 kHz, nominal model).

The controller knows only the *nominal* robot (no payload, nominal masses and inertias, no
friction):

- ``"computed_torque"``: :math:`\tau = M_0(q)(\ddot q_r + K_d(\dot q_r - \dot q)
  + K_p(q_r - q)) + C_0\dot q + g_0`, gains in 1/s^2 and 1/s;
- ``"pd_gravity"``: :math:`\tau = K_p(q_r - q) + K_d(\dot q_r - \dot q) + g_0(q)`, gains in
  N m/rad and N m s/rad.

The default gains place both loops at natural frequency :math:`\omega` and damping ratio
:math:`\zeta`: :math:`K_p = \omega^2`, :math:`K_d = 2\zeta\omega`, times the nominal
inertia's diagonal at the start pose for PD + gravity. The arithmetic of a tick is in
:mod:`vqtam.robot.plants.move_kernel`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._validation import check_array

__all__ = ["CONTROLLERS", "joint_gains"]

#: Joint controllers: name -> description.
CONTROLLERS = {
    "computed_torque": "M0(q) (qdd_r + Kd e_d + Kp e) + C0 qd + g0 (nominal model)",
    "pd_gravity": "Kp e + Kd e_d + g0(q) (nominal gravity)",
}


def joint_gains(
    controller: str, bandwidth: float, damping: float, gains: Any, n_joints: int, inertia=None
) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd), each (n_joints,): ``gains`` checked, or the defaults of ``controller``.

    Parameters
    ----------
    controller : {"computed_torque", "pd_gravity"}
    bandwidth, damping : float
        omega (rad/s) and zeta of the default gains.
    gains : (kp, kd) or None
        Explicit gains (a scalar or one per joint each), taken as given.
    n_joints : int
    inertia : callable () -> ndarray (n_joints, n_joints), optional
        The nominal M(q0), asked for only by the PD + gravity defaults.
    """
    if gains is not None:
        try:
            kp, kd = gains
        except (TypeError, ValueError):
            raise ValueError(f"gains must be a pair (kp, kd), got {gains!r}") from None
        kp = check_array(np.broadcast_to(kp, n_joints), "gains kp", ndim=1)
        kd = check_array(np.broadcast_to(kd, n_joints), "gains kd", ndim=1)
        return kp.copy(), kd.copy()
    w, z = bandwidth, damping
    kp, kd = np.full(n_joints, w * w), np.full(n_joints, 2.0 * z * w)
    if controller == "pd_gravity":
        m_diag = np.diag(inertia())
        kp, kd = kp * m_diag, kd * m_diag
    return kp, kd
