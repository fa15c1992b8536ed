"""Walk-through teaching: guide the plant through via points and record what it reached.

As with a teach pendant (the paper, section 3.1), the operator drives the arm to each via point
and the controller stores the joint angles it *measures* there, perturbations included; those
recorded states, not the intended via points, are the training trajectory.

A via point given more than once (the crossing of an eight, and its closing state) is taught
once and its recorded state reused, as a pendant program stores a point once and refers to it
again: the recorded trajectory then has the same repeated states as the intended one, which a
closed trajectory needs (:meth:`vqtam.TrajectoryModel.fit` with ``cyclic=True`` drops a last
state equal to the first). Pass ``reuse_repeats=False`` to visit every row anew.
"""

from __future__ import annotations

import numpy as np

from ..._validation import check_array
from ..plants.plant import Plant

__all__ = ["TeachingFault", "teach"]


class TeachingFault(RuntimeError):
    """The plant stopped (or failed) while it was guided to a via point.

    ``via_point`` is its index; ``stop_reason`` the plant's own (``"collision"``, ...) or
    ``"plant_error"``; the plant's exception is the ``__cause__``.
    """

    def __init__(self, via_point: int, exc: BaseException) -> None:
        from ...io.safe import shorten

        self.via_point = via_point
        self.stop_reason = getattr(exc, "stop_reason", "plant_error")
        super().__init__(
            f"teaching via point {via_point}: the plant stopped ({type(exc).__name__}: "
            f"{shorten(str(exc), 200)})"
        )


def teach(
    plant: Plant,
    via_points,
    *,
    reuse_repeats: bool = True,
    return_timestamps: bool = False,
    timeout: float | None = None,
):
    """Record the states a plant reaches when guided through ``via_points``.

    Parameters
    ----------
    plant : Plant
    via_points : array_like, shape (n_points, n_joints)
        Intended joint angles, radians, in teaching order.
    reuse_repeats : bool, default=True
        Teach a via point that repeats an earlier one (identical row) only once.
    return_timestamps : bool, default=False
        Also return the timestamp of each recorded state.
    timeout : float, optional
        Passed to :meth:`Plant.read`, seconds.

    Returns
    -------
    states : ndarray, shape (n_points, n_joints)
        Measured joint angles, radians.
    timestamps : ndarray, shape (n_points,)
        Only with ``return_timestamps=True``; seconds on the plant's clock.

    Raises
    ------
    ValueError
        Via points of the wrong shape or not finite; a measurement missing or not finite.
    TeachingFault
        The plant raised while moving or measuring (a protective stop of the MuJoCo plant, a
        FloatingPointError of a diverging simulation, a driver's error).
    """
    if not isinstance(plant, Plant):
        raise TypeError(f"plant must be a vqtam.robot.Plant, got {type(plant).__name__}")
    via = check_array(via_points, "via_points", ndim=2, n_cols=plant.n_joints)
    states = np.empty_like(via)
    stamps = np.empty(len(via))
    taught: dict[bytes, int] = {}
    for k, point in enumerate(via):
        key = point.tobytes()
        if reuse_repeats and key in taught:
            states[k] = states[taught[key]]
            stamps[k] = stamps[taught[key]]
            continue
        try:
            plant.command(point)
            m = plant.read(timeout)
        except (RuntimeError, ArithmeticError, OSError) as exc:
            raise TeachingFault(k, exc) from exc
        if m is None:
            raise ValueError(f"teaching via point {k}: the plant returned no measurement")
        q = np.asarray(m.q, dtype=float)
        if q.shape != (plant.n_joints,) or not np.all(np.isfinite(q)):
            raise ValueError(
                f"teaching via point {k}: the plant measured {q!r}, expected {plant.n_joints} "
                "finite joint angles"
            )
        states[k] = q
        stamps[k] = m.timestamp
        taught[key] = k
    return (states, stamps) if return_timestamps else states
