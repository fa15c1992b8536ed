r"""E8: the memory a trajectory needs against the length of its repeated stretch.

The paper explains why its eights need ``memory >= 2`` (section 4): at the crossing the map
must know the current state *and* the last one, which tells the lobe it came from. The same
argument, generalised, predicts the memory of any trajectory that passes a stretch of L
states twice in the same direction and leaves it to a different side each time: at the last
state of the stretch the next state depends on where the stretch was entered, and only a
window of the L stretch states *plus the state before them* holds that, so

.. math:: n_\theta^{\min} = L + 1 .

E8 tests this prediction on trajectories built in the PUMA 560's workspace.

Trajectories (:mod:`vqtam.study.experiments.e8_paths`)
------------------------------------------
A closed path in a plane of the PUMA's workspace: the stretch of L states, one lobe to one
side, the stretch again, the mirrored lobe (L = 1 is a figure-eight); the stretch states are
solved once, so they repeat exactly. :data:`GEOMETRIES` holds three planes.

Protocol (the study's, :mod:`vqtam.study.runner.protocol`)
---------------------------------------------------
For each geometry, seed and stretch length: teach on the kinematic PUMA (tracking noise,
repeated via points taught once), train VQTAM with the paper's settings (and the look-up
table, a reference that needs no training) for every memory 1 .. L + ``extra_memories``,
reproduce in closed loop for two periods from the operator's start (the window that ends at
c_1), and call the run *reproduced* when every setpoint is within
:data:`~vqtam.study.runner.protocol.ORDER_TOLERANCE_FRACTION` of the smallest distance between two
distinct states from the recorded state the trajectory calls for (as E1 counts states
against the recorded eight). The smallest memory that reproduces
is the smallest memory whose run and every longer memory's run reproduce.

Two criteria are recorded per run: *in order* (every setpoint is nearer the state it should be
than any other state: the order the memory is about) and *reproduced* (in order and within the
tolerance: the order and the accuracy). The prediction is about the order.

Verdict (:func:`vqtam.study.claims.stretch.verdict`)
----------------------------------------------------
Judged on the order: reproduced when the smallest memory equals L + 1 in every (geometry,
seed, L) case of VQTAM; partly when it does in at least :data:`PARTLY_SHARE` of them; not
reproduced otherwise. The accuracy criterion is reported beside it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..runner.protocol import fit_method, single_threaded_numba, unit_seeds
from ..runner.sweep import Task
from ..settings_beyond import PROTOCOLS, E8Settings
from ._extra import as_study_tasks, run_records, trial_kwargs
from .e8_paths import GEOMETRIES, StretchTrajectory, reproduces, stretch_trajectory

__all__ = [
    "GEOMETRIES",
    "E8Settings",
    "StretchTrajectory",
    "run_e8",
    "smallest_memories",
    "stretch_trajectory",
    "summarize_e8",
]

#: Methods of E8: VQTAM with the study's settings and the look-up table (reference).
E8_METHODS = ("VQTAM", "LookupTable")

#: Share of cases at which the prediction must hold for "partly".
PARTLY_SHARE = 0.8

#: First spawn key of E8's seed sequences (unit_seeds' eight index), clear of the eights' 0-3.
SEED_KEY = 800


def run_case(
    settings: E8Settings,
    geometry: str,
    seed: int,
    study_model: tuple[tuple[str, Any], ...],
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[dict[str, Any]]:
    """Every stretch length and memory of one geometry and seed (one study trial).

    Returns
    -------
    list of dict
        One record per (stretch, method, memory): ``geometry``, ``seed``, ``stretch``,
        ``method``, ``memory``, ``predicted_memory``, ``in_order`` (every setpoint nearest
        the state it should be), ``reproduced`` (in order and within the tolerance),
        ``max_error_deg``.
    """
    from ...robot import KinematicPuma, reproduce, teach

    g = list(GEOMETRIES).index(geometry)
    seeds = unit_seeds(base_seed, SEED_KEY + g, seed)
    params = dict(study_model)
    out = []
    with single_threaded_numba():
        for L in settings.stretches:
            traj = stretch_trajectory(
                L, geometry, settings.lobe_states, settings.spacing, settings.lobe_width
            )
            tol = traj.tolerance()
            for protocol in settings.protocols:
                plant = KinematicPuma(tracking_std_deg=tracking_std_deg, random_state=seeds.teach)
                taught = teach(plant, traj.joints, reuse_repeats=protocol == "once").copy()
                taught[-1] = taught[0]  # closed: the last row is the first state's recording
                for method, memory in _runs(settings, L, protocol):
                    model = fit_method(method, taught, {**params, "memory": memory}, seeds.train)
                    plant = KinematicPuma(
                        tracking_std_deg=tracking_std_deg, random_state=seeds.plant
                    )
                    log = reproduce(model, plant, model.start_histories_[0], 2 * traj.period)
                    in_order, ok, err = reproduces(log.setpoints, taught, tol)
                    out.append(
                        {
                            "geometry": geometry,
                            "seed": seed,
                            "stretch": L,
                            "protocol": protocol,
                            "method": method,
                            "memory": memory,
                            "predicted_memory": L + 1,
                            "in_order": in_order,
                            "reproduced": ok,
                            "max_error_deg": float(np.rad2deg(err)),
                        }
                    )
    return out


def _runs(settings: E8Settings, L: int, protocol: str):
    """(method, memory) of one stretch and protocol: every memory 1 .. L + extra for both
    methods taught once; taught at each pass, VQTAM only (the look-up table's reference is
    the taught-once run)."""
    methods = E8_METHODS if protocol == "once" else ("VQTAM",)
    return [(m, k) for m in methods for k in range(1, L + settings.extra_memories + 1)]


def tasks(
    settings: E8Settings,
    study_model: tuple[tuple[str, Any], ...],
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[Task]:
    """One :class:`~vqtam.study.runner.sweep.Task` per (geometry, seed)."""
    common = trial_kwargs(settings.check(), study_model, tracking_std_deg, base_seed)
    return [
        Task(
            run_case,
            {
                **common,
                "geometry": g,
                "seed": s,
            },
            f"E8 {g} seed {s}",
        )
        for g in settings.geometries
        for s in range(settings.n_seeds)
    ]


def run_e8(
    settings: E8Settings | None = None,
    study_model: tuple[tuple[str, Any], ...] | None = None,
    *,
    n_jobs: int = 1,
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[dict[str, Any]]:
    """Run E8 (through :func:`~vqtam.study.runner.sweep.run_trials`) and return its tidy
    records."""
    return run_records(
        tasks, settings or E8Settings(), study_model, n_jobs, tracking_std_deg, base_seed
    )


def smallest_memories(
    records: list[dict[str, Any]], criterion: str = "in_order"
) -> list[dict[str, Any]]:
    """Per (method, geometry, seed, stretch): the smallest memory that reproduces.

    The smallest memory m such that the runs of m and of every longer memory tried meet
    ``criterion`` (``"in_order"``: the order; ``"reproduced"``: the order within the
    tolerance); ``None`` when the longest memory tried does not.
    """
    if criterion not in ("in_order", "reproduced"):
        raise ValueError(f"criterion must be 'in_order' or 'reproduced', got {criterion!r}")
    groups: dict[tuple, dict[int, bool]] = {}
    for r in records:
        key = (r.get("protocol", "once"), r["method"], r["geometry"], r["seed"], r["stretch"])
        groups.setdefault(key, {})[r["memory"]] = bool(r[criterion])
    out = []
    for (protocol, method, geometry, seed, L), runs in sorted(groups.items()):
        smallest = None
        for m in sorted(runs, reverse=True):
            if not runs[m]:
                break
            smallest = m
        out.append(
            {
                "protocol": protocol,
                "method": method,
                "geometry": geometry,
                "seed": seed,
                "stretch": L,
                "predicted_memory": L + 1,
                "smallest_memory": smallest,
                "as_predicted": smallest == L + 1,
            }
        )
    return out


def summarize_e8(
    records: list[dict[str, Any]],
    method: str = "VQTAM",
    criterion: str = "in_order",
    protocol: str = "once",
) -> dict[str, Any]:
    """The named numbers of E8 for one method and criterion (see :func:`smallest_memories`).

    Returns
    -------
    dict
        ``n_cases``, ``n_as_predicted``, ``share_as_predicted``, ``n_shorter`` (reproduced
        with less memory than predicted), ``n_longer`` (needed more, or none tried sufficed),
        ``stretches`` (list of L), ``median_smallest`` (per L, in that order; None when some
        case has no sufficient memory), and ``method``, ``criterion``.
    """
    rows = [
        r
        for r in smallest_memories(records, criterion)
        if r["method"] == method and r["protocol"] == protocol
    ]
    stretches = sorted({r["stretch"] for r in rows})
    med = []
    for L in stretches:
        vals = [r["smallest_memory"] for r in rows if r["stretch"] == L]
        med.append(None if None in vals else float(np.median(vals)))
    n = len(rows)
    hit = sum(r["as_predicted"] for r in rows)
    shorter = sum(
        r["smallest_memory"] is not None and r["smallest_memory"] <= r["stretch"] for r in rows
    )
    return {
        "method": method,
        "criterion": criterion,
        "protocol": protocol,
        "n_cases": n,
        "n_as_predicted": hit,
        "share_as_predicted": hit / n if n else float("nan"),
        "n_shorter": shorter,
        "n_longer": n - hit - shorter,
        "stretches": stretches,
        "median_smallest": med,
    }


def table_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (protocol, method, criterion, stretch length): the smallest memory found."""
    rows = []
    sm_all = {c: smallest_memories(records, c) for c in ("in_order", "reproduced")}
    protocols = [p for p in PROTOCOLS if any(r["protocol"] == p for r in sm_all["in_order"])]
    for protocol in protocols:
        for method in E8_METHODS:
            for criterion, label in (
                ("in_order", "order"),
                ("reproduced", "order within tolerance"),
            ):
                sm = [
                    r
                    for r in sm_all[criterion]
                    if r["method"] == method and r["protocol"] == protocol
                ]
                for L in sorted({r["stretch"] for r in sm}):
                    vals = [r["smallest_memory"] for r in sm if r["stretch"] == L]
                    found = sorted(v for v in vals if v is not None)
                    rows.append(
                        {
                            "stretch taught": protocol,
                            "method": method,
                            "criterion": label,
                            "stretch L (states)": L,
                            "predicted memory": L + 1,
                            "cases": len(vals),
                            "smallest memory = L + 1": sum(v == L + 1 for v in vals),
                            "smallest memory found": ", ".join(
                                f"{m}: {found.count(m)}" for m in sorted(set(found))
                            )
                            + (f"; none suffices: {vals.count(None)}" if None in vals else ""),
                        }
                    )
    return rows


def study_tasks(study: Any) -> list[Task]:
    """The trials of E8 inside a study run (records under ``"E8"``), from its
    :class:`~vqtam.study.StudySettings`."""
    return as_study_tasks(
        "E8", tasks(study.e8, study.model, study.tracking_std_deg, study.base_seed)
    )
