r"""Dynamic parameters checked before a run: an arm model is checked, not trusted.

A toolbox model can carry numbers no rigid body has: ``DynamicArm("IRB140")`` ran with link
2's centre of mass 198 km from its frame (holding torques of 2.6e7 N m). :func:`check_dynamics`
refuses such a model before the plant is built, in one line naming the link, the parameter and
what was expected. Per link j (standard DH, the toolbox's ``m``, ``r``, ``I``):

mass
    finite and >= 0 (a massless link is allowed: the PUMA 560's link 1, whose mass never
    enters the dynamics, carries only the inertia about its joint axis);
inertia about the centre of mass
    finite, symmetric (to 1e-9 of its largest entry) and positive semi-definite, with the
    principal moments obeying the triangle inequality :math:`I_1 + I_2 \ge I_3` of every rigid
    body (:math:`I_1 + I_2 - I_3 = 2\int \rho\, z^2 \ge 0`) up to :data:`TRIANGLE_SLACK`
    (published identified values break it a little: the PUMA 560's link 3 by 9 %, 0.0125 +
    0.066 < 0.086 kg m^2, the UR10's link 6 by 25 %, rounded to one digit); zero inertia is a
    point mass (the UR3/UR5 models). A massless link may hold a rotor's inertia about one axis only
    (rank <= 1), which no triangle inequality constrains.
centre of mass
    within :data:`LINK_BODY_RADIUS` of the link's reach: the distance from frame j's origin to
    frame j-1's, :math:`L_j = \sqrt{a_j^2 + d_j^2}` (for a prismatic joint with the largest
    |d| of its range), the segment the link's body spans; :math:`\|r_j\| \le L_j + 0.15` m.

What it does not check: that the parameters are *right* (a consistent but wrong mass passes),
friction and rotor parameters, the inertia of massless links beyond its rank.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["LINK_BODY_RADIUS", "TRIANGLE_SLACK", "check_dynamics", "link_reach"]

#: Metres a link's centre of mass may lie beyond the segment between its frame origins: the
#: radius of a link's housing about that segment (an industrial arm's are under 15 cm).
LINK_BODY_RADIUS = 0.15

#: Share by which I1 + I2 may fall short of I3 (identified, rounded data): 0.3 accepts the
#: PUMA 560 and the UR10 as published, refuses a tensor no body has by more.
TRIANGLE_SLACK = 0.3

_TOL = 1e-9


def link_reach(link: Any) -> float:
    """:math:`L_j = \\sqrt{a^2 + d^2}` of a standard-DH link, m (largest |d| if prismatic)."""
    a = float(getattr(link, "a", 0.0) or 0.0)
    d = float(getattr(link, "d", 0.0) or 0.0)
    if getattr(link, "isprismatic", False):
        qlim = getattr(link, "qlim", None)
        if qlim is not None and np.all(np.isfinite(qlim)):
            d = max(abs(d + float(qlim[0])), abs(d + float(qlim[1])), abs(d))
    return float(np.hypot(a, d))


def check_dynamics(robot: Any, name: str | None = None) -> None:
    """Refuse a model whose dynamic parameters no rigid body has (see the module docstring).

    Parameters
    ----------
    robot : roboticstoolbox DHRobot
        With ``links`` carrying ``m`` (kg), ``r`` (3,) m and ``I`` (3, 3) kg m^2.
    name : str, optional
        The arm's name in the message (default ``robot.name``).

    Raises
    ------
    ValueError
        One line: the arm, the link (1-based), the parameter, its value, what was expected.
    """
    arm = name or getattr(robot, "name", "the arm")
    for j, link in enumerate(getattr(robot, "links", ()), start=1):
        where = f"robot {arm!r} link {j}"
        m = float(getattr(link, "m", 0.0) or 0.0)
        if not np.isfinite(m) or m < 0:
            raise ValueError(f"{where}: mass {m} kg, expected a finite mass >= 0")
        r = np.asarray(getattr(link, "r", np.zeros(3)), dtype=float).ravel()
        inertia = np.asarray(getattr(link, "I", np.zeros((3, 3))), dtype=float).reshape(3, 3)
        if not np.all(np.isfinite(r)) or not np.all(np.isfinite(inertia)):
            raise ValueError(f"{where}: non-finite centre of mass or inertia")
        _check_inertia(inertia, m, where)
        bound = link_reach(link) + LINK_BODY_RADIUS
        dist = float(np.linalg.norm(r))
        if m > 0 and dist > bound:
            raise ValueError(
                f"{where}: centre of mass {_metres(dist)} from the link frame, beyond the "
                f"link's reach {bound:.3f} m (its length {link_reach(link):.3f} m + "
                f"{LINK_BODY_RADIUS:g} m); an implausible model, refused"
            )


def _check_inertia(inertia: np.ndarray, m: float, where: str) -> None:
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > _TOL * scale:
        raise ValueError(f"{where}: inertia tensor is not symmetric")
    ev = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))  # ascending
    if ev[0] < -_TOL * scale:
        raise ValueError(
            f"{where}: inertia tensor has principal moment {ev[0]:.4g} kg m^2 < 0, expected "
            "positive semi-definite"
        )
    if m == 0:
        if np.sum(ev > _TOL * scale) > 1:
            raise ValueError(
                f"{where}: a massless link with inertia about more than one axis (principal "
                f"moments {np.array2string(ev, precision=4)} kg m^2), expected a rotor's"
            )
        return
    if ev[0] + ev[1] < (1 - TRIANGLE_SLACK) * ev[2] - _TOL * scale:
        raise ValueError(
            f"{where}: principal moments {np.array2string(ev, precision=4)} kg m^2 break the "
            f"triangle inequality I1 + I2 >= I3 of every rigid body (by more than "
            f"{TRIANGLE_SLACK:.0%})"
        )


def _metres(x: float) -> str:
    return f"{x / 1000:.3g} km" if x >= 1000 else f"{x:.3g} m"
