"""E1r: memory 1 with the crossing recorded at each pass, against the noise ratio.

With the crossing recorded at each pass (:func:`~vqtam.study.runner.protocol.teach_eight`,
``crossing="each pass"``), the map holds two recordings of the crossing that differ by the
*teaching* noise; in closed loop the arm reaches each setpoint up to the *tracking* noise.
Memory 1 tells the two passes apart when the recordings are farther apart than the arm's
error, so whether it reproduces the eight (C1p) is a function of the ratio teaching /
tracking, not of either size. E1r measures it on a small grid (:data:`TEACHING_STDS_DEG` x
:data:`TRACKING_STDS_DEG`): per cell, the runs whose every setpoint is the state the eight
calls for (``in_sequence``, as C1 counts them).

One trial per (eight, seed): the recording at each teaching noise (seeds of
:func:`~vqtam.study.runner.protocol.unit_seeds`), VQTAM memory 1 with the study's settings, one
closed loop per tracking noise. Records under ``"E1_ratio"``; their cells are
:func:`vqtam.study.stats.noise_ratio_cells`, their figure
:func:`vqtam.study.report.figures_readings.e1_noise_ratio`.
"""

from __future__ import annotations

from typing import Any

from ..runner.protocol import (
    fit_method,
    measure,
    order_tolerance,
    single_threaded_numba,
    teach_eight,
    unit_seeds,
)
from ..runner.sweep import Task

__all__ = [
    "TEACHING_STDS_DEG",
    "TRACKING_STDS_DEG",
    "ratio_unit",
    "study_tasks",
]

#: The grid (degrees per joint): teaching noise of the recording x tracking noise of the loop.
TEACHING_STDS_DEG = (0.05, 0.5, 2.0)
TRACKING_STDS_DEG = (0.05, 0.5, 2.0)
#: Seeds per eight of the grid in the full study (40 runs per cell; see :func:`study_tasks`).
N_SEEDS = 10


def ratio_unit(
    settings: Any,
    eight_index: int,
    seed: int,
    teaching_stds_deg=TEACHING_STDS_DEG,
    tracking_stds_deg=TRACKING_STDS_DEG,
) -> list[dict[str, Any]]:
    """Every cell of the grid for one eight and seed (memory 1, crossing at each pass)."""
    from ...robot import KinematicPuma, figure_eights, reproduce

    eight = figure_eights()[eight_index]
    seeds = unit_seeds(settings.base_seed, eight_index, seed)
    tol = order_tolerance(eight)
    params = {**settings.model_params, "memory": 1}
    out = []
    with single_threaded_numba():
        for teach_std in teaching_stds_deg:
            taught = teach_eight(eight, teach_std, seeds.teach, "each pass")
            model = fit_method("VQTAM", taught, params, seeds.train)
            for track_std in tracking_stds_deg:
                plant = KinematicPuma(tracking_std_deg=track_std, random_state=seeds.plant)
                log = reproduce(model, plant, model.start_histories_[0], settings.n_steps)
                m = measure(log, eight, taught, tol)
                out.append(
                    {
                        "eight": eight.name,
                        "seed": seed,
                        "teaching_std_deg": float(teach_std),
                        "tracking_std_deg": float(track_std),
                        "in_sequence": bool(m["whole_eight"] and m.get("in_sequence", True)),
                        "whole_eight": bool(m["whole_eight"]),
                    }
                )
    return out


def study_tasks(study: Any) -> list[Task]:
    """The grid's trials inside a study (``min(N_SEEDS, n_seeds // 2)`` seeds per eight, at
    least 1: 10 in the full study, 2 with ``--quick``)."""
    from ...robot import EIGHT_NAMES
    from ._extra import as_study_tasks

    if not getattr(study, "each_pass", True):
        return []
    n = min(N_SEEDS, max(1, study.n_seeds // 2))  # full 10, --quick 2: its time budget
    return as_study_tasks(
        "E1_ratio",
        [
            Task(
                ratio_unit,
                {"settings": study, "eight_index": k, "seed": s},
                f"E1r {name} seed {s}",
            )
            for s in range(n)
            for k, name in enumerate(EIGHT_NAMES)
        ],
    )
