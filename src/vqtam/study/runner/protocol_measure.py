"""Step 4 of the protocol: measure a reproduction against the eight (eq. 14 and the order).

:func:`measure` reads a closed-loop log, :func:`one_step` the open-loop one-step predictions;
a state counts within :func:`order_tolerance` of the state the eight calls for.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ...metrics import nrmse

__all__ = [
    "BETWEEN_STATES",
    "ORDER_TOLERANCE_FRACTION",
    "learned_bytes",
    "lobes_retraced",
    "measure",
    "one_step",
    "order_tolerance",
]

#: A reproduced state counts when it is within this fraction of the smallest distance between
#: two distinct states of the eight (so that it cannot be taken for another state).
ORDER_TOLERANCE_FRACTION = 0.25

#: A setpoint farther than this from every recorded state lies *between* states (radians):
#: a blend, as the interpolating neurons of a map answer; 1 degree.
BETWEEN_STATES = float(np.deg2rad(1.0))


def one_step(
    model: Any, eight: Any, taught: np.ndarray, tol: float, n_steps: int
) -> dict[str, Any]:
    """Open-loop one-step reading: each window of the *recorded* states, no carry-over.

    Prediction j (j = 0 .. n_steps - 1) is ``model.predict_next`` of the recorded window that
    ends at state j mod 8 (the closed loop's start window for j = 0); wrap the model in
    :class:`InputNoise` for noisy inputs.

    Returns
    -------
    dict
        ``nrmse_setpoints`` (radians, eq. 14 against the desired states, as the closed loop's),
        ``nrmse_retrieval`` (against the recorded states), ``whole_eight`` (every
        prediction within ``tol`` of its recorded next state), ``in_order`` (predictions
        within ``tol``, of ``n_steps``), ``between_states``.
    """
    cyc = np.asarray(taught)[:-1]
    n_cycle, m = len(cyc), int(model.memory)
    idx = np.arange(n_steps)
    preds = np.array(
        [model.predict_next(cyc[(j - m + 1 + np.arange(m)) % n_cycle]) for j in idx], dtype=float
    )
    recorded = cyc[(idx + 1) % n_cycle]
    ok = np.linalg.norm(preds - recorded, axis=1) <= tol
    dist = np.linalg.norm(preds[:, None, :] - cyc[None, :, :], axis=2).min(axis=1)
    return {
        "nrmse_setpoints": nrmse(eight.desired(n_steps), preds),
        "nrmse_retrieval": nrmse(recorded, preds),
        "whole_eight": bool(ok.all()),
        "in_order": int(ok.sum()),
        "between_states": float(np.mean(dist > BETWEEN_STATES)),
    }


def order_tolerance(eight: Any) -> float:
    """:data:`ORDER_TOLERANCE_FRACTION` of the smallest distance between distinct states, rad.

    On the four eights of :func:`vqtam.robot.figure_eights` it is 5.6 - 7.9 degrees: far above
    the tracking noise of the protocol and far below the distance of the blend that memory 1
    produces at the crossing from either successor.
    """
    c = np.asarray(eight.joints)[list(eight.distinct_states)]
    d = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)
    return float(ORDER_TOLERANCE_FRACTION * d[d > 0].min())


def _taught_eight(eight: Any, taught: np.ndarray) -> Any:
    """The eight with the recorded states in place of the intended ones."""
    return dataclasses.replace(eight, joints=taught)


def measure(log: Any, eight: Any, taught: np.ndarray, tol: float) -> dict[str, Any]:
    """What a reproduction achieved, from its log.

    Parameters
    ----------
    log : vqtam.robot.ReproductionLog
        A reproduction started at the crossing (state 0).
    eight : vqtam.robot.Eight
        The desired eight.
    taught : ndarray, shape (9, 6)
        The recorded states the model learned.
    tol : float
        :func:`order_tolerance` of the eight, radians.

    Returns
    -------
    dict
        ``completed`` (the loop ran every step), and, radians:
        ``nrmse_setpoints``: eq. 14 between the desired states (``eight.desired(n)``: states
        1, 2, ... of the eight) and the setpoints the model retrieved (the paper's
        theta-hat); ``nrmse_measured``: the same for the joints the plant reached;
        ``nrmse_retrieval``: setpoints against the *recorded* states (what was learned);
        ``tracking``: setpoints against the measured joints. Counts (of the 7 distinct
        states): ``in_order``: states the setpoints reach from their predecessor on the eight
        (:meth:`Eight.reproduced` on the recorded eight, tolerance ``tol``);
        ``whole_eight``: all 7 in order (the eight reproduced); ``in_sequence``: every
        setpoint within ``tol`` of the recorded state the eight calls for at that step (the
        lobes in the eight's order, lap after lap); ``visited``: states the
        setpoints pass; ``lobes``: lobes
        with a visited state; ``lobes_retraced``: lobes retraced whole (:func:`lobes_retraced`,
        the paper's "half" of the eight); ``successor``: whether state 1 or 5 (the crossing's two
        successors) is ever reached; ``in_order_measured``: :meth:`Eight.reproduced` of the
        measured joints against the intended eight with its default 3-degree tolerance (the
        robot loop's own measure). ``between_states``: the share of setpoints farther than
        :data:`BETWEEN_STATES` from every recorded state (blends of states).
    """
    n = log.n_steps
    sp = log.setpoints
    out: dict[str, Any] = {"completed": bool(log.stop_reason == "completed"), "n_steps": n}
    if n == 0:
        nan = float("nan")
        out.update(
            nrmse_setpoints=nan,
            nrmse_measured=nan,
            nrmse_retrieval=nan,
            tracking=nan,
            in_order=0,
            whole_eight=False,
            in_sequence=False,
            visited=0,
            lobes=0,
            lobes_retraced=0,
            successor=False,
            in_order_measured=0,
            between_states=float("nan"),
        )
        return out
    desired = eight.desired(n)
    ref = _taught_eight(eight, taught)
    path = np.vstack([taught[:1], sp])
    visited = ref.visited(path, tol)
    in_order = len(ref.reproduced(path, tol))
    retraced = lobes_retraced(ref, path, tol)
    out.update(
        nrmse_setpoints=nrmse(desired, sp),
        nrmse_measured=nrmse(desired, log.measured),
        nrmse_retrieval=nrmse(ref.desired(n), sp),
        tracking=nrmse(sp, log.measured),
        in_order=in_order,
        whole_eight=in_order == len(eight.distinct_states),
        in_sequence=bool(np.all(np.linalg.norm(sp - ref.desired(n), axis=1) <= tol)),
        visited=len(visited),
        lobes=len(ref.lobes_visited(path, tol)),
        lobes_retraced=retraced,
        successor=bool({1, 5} & set(visited)),
        in_order_measured=len(eight.reproduced(log.trajectory(include_start=True))),
        between_states=float(
            np.mean(
                np.linalg.norm(sp[:, None, :] - ref.cycle[None, :, :], axis=2).min(axis=1)
                > BETWEEN_STATES
            )
        ),
    )
    return out


def lobes_retraced(eight: Any, path: np.ndarray, tol: float) -> int:
    """How many lobes a path retraces whole: crossing, its three states, crossing, in order.

    A lobe counts when five consecutive rows of ``path`` come within ``tol`` of the crossing,
    the lobe's three states in order and the crossing again (0, 1, 2, 3, 4 or 4, 5, 6, 7, 0
    of the cycle): the half of the eight that the paper's Fig. 3b shows
    memory 1 retrieving.

    Parameters
    ----------
    eight : vqtam.robot.Eight
        Its ``cycle`` (8, n_dims) and ``lobes`` ((1, 2, 3), (5, 6, 7)).
    path : ndarray, shape (n_steps, n_dims)
        Radians, the start included.
    tol : float
        Radians.
    """
    cyc = np.asarray(eight.cycle)
    near = np.linalg.norm(np.asarray(path)[:, None, :] - cyc[None, :, :], axis=2) <= tol
    n_cycle = len(cyc)
    count = 0
    for lobe in eight.lobes:
        chain = [(lobe[0] - 1) % n_cycle, *lobe, (lobe[-1] + 1) % n_cycle]
        n = len(near) - len(chain) + 1
        if n > 0:
            run = np.ones(n, dtype=bool)
            for i, state in enumerate(chain):
                run &= near[i : i + n, state]
            count += bool(run.any())
    return int(count)


def learned_bytes(model: Any) -> int:
    """Bytes of a fitted model's learned state: the arrays it saves, less the training data.

    ``TrajectoryModel`` and the baselines keep a copy of their training sequences (for
    ``start_histories_``); that copy is not counted. The look-up table's stored windows and
    successors *are* its learned state and are counted.
    """
    _, arrays = model._get_state()
    return int(
        sum(np.asarray(a).nbytes for k, a in arrays.items() if not k.startswith("sequence_"))
    )
