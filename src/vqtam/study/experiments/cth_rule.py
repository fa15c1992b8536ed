"""What our CTH is, measured: a nearest recorded state, its successor, the context at a tie.

Our CTH (:mod:`vqtam.baselines.cth`, a reconstruction from the published mechanisms) recalls
in two steps: the state nearest to the current input s(t) (competitive weights), then the
successor of that state its context picks (lateral and context weights). On the eights this
amounts to a plain rule, :func:`nearest_state_successor`:

1. the recorded state nearest to s(t) (Euclidean over the joints);
2. its successor on the recorded trajectory;
3. at the crossing (one recorded state with two successors), the successor whose context
   (the recorded states before it) is nearest to the input's window: the predecessor breaks
   the tie; an exact tie (memory 1) goes to the first pass.

:func:`agreement_unit` measures how often CTH's answer *is* the rule's on noisy inputs
(recorded windows plus white noise at several variances); the study reports it beside C4b,
which is therefore tested against this rule, not against the publications' unread equations.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..runner.protocol import single_threaded_numba, teach_eight, unit_seeds
from ..runner.sweep import Task

__all__ = ["VARIANCES_DEG2", "agreement_unit", "nearest_state_successor", "study_tasks"]

#: The per-joint noise variances (deg^2) of the noisy inputs: E3's noisy grid.
VARIANCES_DEG2 = (1.0, 4.0, 10.0, 25.0, 50.0, 100.0, 200.0, 400.0)
#: Noisy inputs per eight and variance (4 eights x 8 variances x 50 = 1,600).
N_PER_LEVEL = 50
#: Spawn key of the inputs' noise (clear of the study's other streams).
SEED_KEY = 700


def nearest_state_successor(history: np.ndarray, taught: np.ndarray) -> np.ndarray:
    """The rule's next state for a window ``history`` on a closed recorded trajectory.

    Parameters
    ----------
    history : ndarray, shape (memory, n_dims)
        The input window, oldest first (radians).
    taught : ndarray, shape (n + 1, n_dims)
        The recorded closed trajectory (last row = first).

    Returns
    -------
    ndarray, shape (n_dims,)
        The recorded successor of the recorded state nearest to ``history[-1]``; among
        several passes of that state (the crossing), the one whose preceding recorded window
        is nearest to ``history`` (ties: the first pass).
    """
    h = np.asarray(history, dtype=float)
    cyc = np.asarray(taught, dtype=float)[:-1]
    n, m = len(cyc), len(h)
    d = np.linalg.norm(cyc - h[-1], axis=1)
    nearest = cyc[int(np.argmin(d))]
    passes = [i for i in range(n) if np.array_equal(cyc[i], nearest)]
    if len(passes) > 1:
        x = h[::-1].ravel()  # newest first
        ctx = [cyc[(i - np.arange(m)) % n].ravel() for i in passes]
        dist = [float(np.linalg.norm(x - c)) for c in ctx]
        i = passes[int(np.argmin(dist))]
    else:
        i = passes[0]
    return cyc[(i + 1) % n]


def agreement_unit(
    eight_index: int,
    seed: int = 0,
    base_seed: int = 0,
    tracking_std_deg: float = 0.5,
    memory: int = 2,
    n_per_level: int = N_PER_LEVEL,
    variances_deg2: tuple[float, ...] = VARIANCES_DEG2,
) -> list[dict[str, Any]]:
    """CTH against :func:`nearest_state_successor` on noisy windows of one recorded eight.

    Each input is a recorded window (a random phase of the cycle) plus N(0, variance) per
    joint. Returns one record per variance: ``eight``, ``seed``, ``variance_deg2``, ``n``,
    ``agree`` (CTH's prediction equal to the rule's, to 1e-12 rad), ``agree_table`` (the
    look-up table's prediction equal to the rule's, for contrast).
    """
    from ...baselines import CTH, LookupTable
    from ...robot import figure_eights

    eight = figure_eights()[eight_index]
    seeds = unit_seeds(base_seed, eight_index, seed)
    taught = teach_eight(eight, tracking_std_deg, seeds.teach)
    cyc = taught[:-1]
    rng = np.random.default_rng(
        np.random.SeedSequence(base_seed, spawn_key=(SEED_KEY, eight_index, seed))
    )
    out = []
    with single_threaded_numba():
        cth = CTH(memory=memory).fit(taught, cyclic=True)
        table = LookupTable(memory=memory).fit(taught, cyclic=True)
        for v in variances_deg2:
            agree = agree_table = 0
            for _ in range(n_per_level):
                end = int(rng.integers(len(cyc)))
                window = cyc[(end - memory + 1 + np.arange(memory)) % len(cyc)]
                noisy = window + rng.normal(0.0, np.deg2rad(np.sqrt(v)), size=window.shape)
                want = nearest_state_successor(noisy, taught)
                agree += bool(np.allclose(cth.predict_next(noisy), want, rtol=0, atol=1e-12))
                agree_table += bool(
                    np.allclose(table.predict_next(noisy), want, rtol=0, atol=1e-12)
                )
            out.append(
                {
                    "eight": eight.name,
                    "seed": seed,
                    "variance_deg2": float(v),
                    "n": n_per_level,
                    "agree": agree,
                    "agree_table": agree_table,
                }
            )
    return out


def study_tasks(study: Any) -> list[Task]:
    """One trial per eight (seed 0), records under ``"CTH_rule"``."""
    from ...robot import EIGHT_NAMES
    from ._extra import as_study_tasks

    memory = int(dict(study.model).get("memory", 2))
    return as_study_tasks(
        "CTH_rule",
        [
            Task(
                agreement_unit,
                {
                    "eight_index": k,
                    "seed": 0,
                    "base_seed": study.base_seed,
                    "tracking_std_deg": study.tracking_std_deg,
                    "memory": memory,
                },
                f"CTH rule {name}",
            )
            for k, name in enumerate(EIGHT_NAMES)
        ],
    )
