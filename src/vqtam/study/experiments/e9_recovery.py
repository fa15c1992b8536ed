r"""E9: back to the eight from a wrong start.

The paper asks the network to be robust to the arm reaching only a *neighbourhood* of each
target: "the generated responses should be stable, i.e., close enough to the states of the
learned trajectory" (section 3.1). E9 starts the closed loop from initial histories that are
off the eight and counts how often, and within how many steps, each method comes back to it.

Protocol (the study's, :mod:`vqtam.study.runner.protocol`)
---------------------------------------------------
For each eight and seed: teach on the kinematic PUMA, fit the methods of :data:`E9_METHODS`
(VQTAM with the study's settings and winner output, VQTAM with the local-linear output
``output="llm"``, the look-up table) with the same memory. For each of ``n_draws`` draws, every
row of the operator's initial history (``start_histories_[0]``, the window ending at the
crossing) is moved by ``delta`` degrees (Euclidean norm over the six joints) along a random
direction of its own; the directions are drawn once per draw and scaled to each ``delta``, so
every method and every perturbation size sees the same directions (paired). The loop
(:func:`vqtam.robot.reproduce`) first moves the arm to the perturbed newest state and runs
``n_steps`` setpoints.

What counts (:func:`return_step`)
---------------------------------
The run is *back on the eight* at setpoint k when the setpoints k .. k + 7 are, one by one,
within :func:`~vqtam.study.runner.protocol.order_tolerance` of the recorded states of one lap in
the
eight's order (some phase j: setpoint k + i near state (j + i) mod 8), so a run that circles one
lobe is not back. ``steps_to_return`` is that k (0: the first setpoint already starts a lap);
``stays``: the run keeps that phase to its last setpoint.

Verdict (:func:`vqtam.study.claims.recovery.verdict`)
-----------------------------------------------------
For the method judged (VQTAM): reproduced when it is back on the eight in at least
:data:`REPRODUCED_SHARE` of the runs at every perturbation up to ``rule_max_deg``; partly when
at least :data:`PARTLY_SHARE` at each; not reproduced otherwise. Larger perturbations are
reported, not judged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..runner.protocol import (
    fit_method,
    order_tolerance,
    single_threaded_numba,
    teach_eight,
    unit_seeds,
)
from ..runner.sweep import Task
from ..settings_beyond import LAP as _LAP
from ..settings_beyond import E9Settings
from ._extra import as_study_tasks, run_records, trial_kwargs

__all__ = [
    "E9_METHODS",
    "E9Settings",
    "perturbed_history",
    "return_step",
    "run_e9",
    "summarize_e9",
]

#: The methods of E9: label -> (METHODS key, extra VQTAM settings).
E9_METHODS: dict[str, tuple[str, dict[str, Any]]] = {
    "VQTAM": ("VQTAM", {}),
    "VQTAM llm": ("VQTAM", {"output": "llm"}),
    "LookupTable": ("LookupTable", {}),
}

#: How the report names the methods.
_LABELS = {
    "VQTAM": "VQTAM (winner output)",
    "VQTAM llm": "VQTAM, local-linear output",
    "LookupTable": "look-up table",
}

#: Share of runs back on the eight for "reproduced", and for "partly".
REPRODUCED_SHARE = 0.9
PARTLY_SHARE = 0.5


def perturbed_history(history: np.ndarray, directions: np.ndarray, delta_deg: float):
    """``history`` with row r moved by ``delta_deg`` degrees along ``directions[r]``.

    Parameters
    ----------
    history : ndarray, shape (memory, n_dims)
        Radians, oldest row first.
    directions : ndarray, shape (memory, n_dims)
        Any non-zero rows (normalised here).
    delta_deg : float

    Returns
    -------
    ndarray, shape (memory, n_dims)
        Radians; each row ``delta_deg`` degrees (Euclidean) from the original.
    """
    u = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    return history + np.deg2rad(delta_deg) * u


def return_step(
    setpoints: np.ndarray, cycle: np.ndarray, tol: float
) -> tuple[int | None, bool, int | None]:
    """The first setpoint from which a whole lap follows in order, and whether it lasts.

    Parameters
    ----------
    setpoints : ndarray, shape (n, n_dims)
        Radians.
    cycle : ndarray, shape (8, n_dims)
        The recorded states of one lap, radians (the crossing in rows 0 and 4).
    tol : float
        Radians.

    Returns
    -------
    steps_to_return : int or None
        k such that setpoints k .. k + 7 are near ``cycle[(j + i) % 8]``, i = 0..7, for some
        phase j; None when no such k exists.
    stays : bool
        The setpoints after k keep that phase to the end.
    phase : int or None
        j, the state setpoint k is at (setpoint k of an undisturbed start is state k + 1).
    """
    n, lap = len(setpoints), len(cycle)
    near = np.linalg.norm(setpoints[:, None, :] - cycle[None, :, :], axis=2) <= tol  # (n, lap)
    i = np.arange(n)
    for k in range(n - lap + 1):
        for j in range(lap):
            if np.all(near[k + np.arange(lap), (j + np.arange(lap)) % lap]):
                rest = i[k:]
                stays = bool(np.all(near[rest, (j + rest - k) % lap]))
                return k, stays, j
    return None, False, None


def run_case(
    settings: E9Settings,
    eight_index: int,
    seed: int,
    study_model: tuple[tuple[str, Any], ...],
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[dict[str, Any]]:
    """Every method, perturbation and draw of one eight and seed (one study trial).

    Returns
    -------
    list of dict
        One record per (method, delta, draw): ``eight``, ``seed``, ``method``, ``draw``,
        ``perturbation_deg``, ``in_rule``, ``returned``, ``steps_to_return`` (None if not),
        ``stays``, ``phase_kept`` (back at the very state an undisturbed start would be at: not
        a skip or the other lobe), ``completed``.
    """
    from ...robot import KinematicPuma, figure_eights, reproduce

    eight = figure_eights()[eight_index]
    seeds = unit_seeds(base_seed, eight_index, seed)
    params = dict(study_model)
    tol = order_tolerance(eight)
    out = []
    with single_threaded_numba():
        taught = teach_eight(eight, tracking_std_deg, seeds.teach)
        cycle = taught[:-1]
        rng = np.random.default_rng([seeds.noise, 9])
        memory = params["memory"]
        directions = rng.normal(size=(settings.n_draws, memory, taught.shape[1]))
        for label, (method, extra) in E9_METHODS.items():
            model = fit_method(method, taught, {**params, **extra}, seeds.train)
            start = np.asarray(model.start_histories_[0])
            for delta in settings.perturbations_deg:
                for draw in range(settings.n_draws):
                    h0 = perturbed_history(start, directions[draw], delta)
                    plant = KinematicPuma(
                        tracking_std_deg=tracking_std_deg, random_state=seeds.plant
                    )
                    log = reproduce(model, plant, h0, settings.n_steps)
                    k, stays, phase = return_step(log.setpoints, cycle, tol)
                    out.append(
                        {
                            "eight": eight.name,
                            "seed": seed,
                            "method": label,
                            "draw": draw,
                            "perturbation_deg": float(delta),
                            "in_rule": bool(delta <= settings.rule_max_deg + 1e-12),
                            "returned": k is not None,
                            "steps_to_return": k,
                            "stays": stays,
                            "phase_kept": k is not None and phase == (k + 1) % _LAP,
                            "completed": log.stop_reason == "completed",
                        }
                    )
    return out


def tasks(
    settings: E9Settings,
    study_model: tuple[tuple[str, Any], ...],
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[Task]:
    """One :class:`~vqtam.study.runner.sweep.Task` per (eight, seed)."""
    from ...robot import EIGHT_NAMES

    common = trial_kwargs(settings.check(), study_model, tracking_std_deg, base_seed)
    return [
        Task(
            run_case,
            {
                **common,
                "eight_index": k,
                "seed": s,
            },
            f"E9 {name} seed {s}",
        )
        for s in range(settings.n_seeds)
        for k, name in enumerate(EIGHT_NAMES)
    ]


def run_e9(
    settings: E9Settings | None = None,
    study_model: tuple[tuple[str, Any], ...] | None = None,
    *,
    n_jobs: int = 1,
    tracking_std_deg: float = 0.5,
    base_seed: int = 0,
) -> list[dict[str, Any]]:
    """Run E9 (through :func:`~vqtam.study.runner.sweep.run_trials`) and return its tidy
    records."""
    return run_records(
        tasks, settings or E9Settings(), study_model, n_jobs, tracking_std_deg, base_seed
    )


def summarize_e9(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The named numbers of E9.

    Returns
    -------
    dict
        ``methods``, ``perturbations_deg`` (sorted), and per method (in that order, one entry
        per perturbation): ``n_runs``, ``share_returned``, ``share_stays`` (back and staying),
        ``median_steps`` (over the runs that came back; None if none did), ``max_steps``,
        ``share_phase_kept``;
        ``rule_perturbations_deg``: those judged.
    """
    methods = [m for m in E9_METHODS if any(r["method"] == m for r in records)]
    deltas = sorted({r["perturbation_deg"] for r in records})
    out: dict[str, Any] = {
        "methods": methods,
        "perturbations_deg": deltas,
        "rule_perturbations_deg": sorted({r["perturbation_deg"] for r in records if r["in_rule"]}),
    }
    for m in methods:
        rows: dict[str, list] = {
            "n_runs": [],
            "share_returned": [],
            "share_stays": [],
            "median_steps": [],
            "max_steps": [],
            "share_phase_kept": [],
        }
        for d in deltas:
            rs = [r for r in records if r["method"] == m and r["perturbation_deg"] == d]
            steps = [r["steps_to_return"] for r in rs if r["returned"]]
            rows["n_runs"].append(len(rs))
            rows["share_returned"].append(float(np.mean([r["returned"] for r in rs])))
            rows["share_stays"].append(float(np.mean([r["returned"] and r["stays"] for r in rs])))
            rows["share_phase_kept"].append(float(np.mean([r["phase_kept"] for r in rs])))
            rows["median_steps"].append(float(np.median(steps)) if steps else None)
            rows["max_steps"].append(int(max(steps)) if steps else None)
        out[m] = rows
    return out


def table_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (method, perturbation) for the report."""
    n = summarize_e9(records)
    rows = []
    for m in n["methods"]:
        r = n[m]
        for i, d in enumerate(n["perturbations_deg"]):
            rows.append(
                {
                    "method": _LABELS.get(m, m),
                    "start perturbation (deg)": d,
                    "judged": d in n["rule_perturbations_deg"],
                    "runs": r["n_runs"][i],
                    "back on the eight (%)": 100.0 * r["share_returned"][i],
                    "and staying (%)": 100.0 * r["share_stays"][i],
                    "at the state it should be (%)": 100.0 * r["share_phase_kept"][i],
                    "steps to return, median": r["median_steps"][i],
                    "steps to return, max": r["max_steps"][i],
                }
            )
    return rows


def study_tasks(study: Any) -> list[Task]:
    """The trials of E9 inside a study run (records under ``"E9"``), from its
    :class:`~vqtam.study.StudySettings`."""
    return as_study_tasks(
        "E9", tasks(study.e9, study.model, study.tracking_std_deg, study.base_seed)
    )
