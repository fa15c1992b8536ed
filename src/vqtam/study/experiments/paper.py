"""The experiments E1-E7 of the paper study, one (eight, seed) at a time.

A trial is one eight and one seed: :func:`kinematic_unit` runs everything on the kinematic
PUMA (E1-E5, the training-parameter and tracking-noise parts of E6, the costs of E7) and
:func:`dynamic_unit` the dynamic-PUMA part of E6. Each returns plain records (dicts of
numbers and strings, radians), so that the same trial gives the same records wherever it
runs (in this process, a joblib worker, a Dask worker); only the fields that are wall-clock
times (E7's ``fit_s`` and ``step_s``) differ between runs.

=======  ===================================================================================
E1       memory 2 and memory 1 in closed loop (the E2 runs of those memories, + traces)
E2       NRMSE against the memory order; also with the crossing recorded at each pass
E3       NRMSE against the variance of white noise added to the input vector, VQTAM,
         LookupTable and CTH on paired noise: closed loop (headline), open-loop one-step,
         sensor noise kept in the delay line
E4       NRMSE against training epochs, Gaussian and rectangular (bubble) neighbourhoods,
         closed loop and one-step; the Gaussian also at other sigma0
E5       the retrieved base-joint angle, both neighbourhoods (from the E4 maps)
E6       training parameters one at a time and tracking noise (kinematic PUMA); payload,
         link masses and friction (dynamic PUMA, :func:`dynamic_unit`)
E7       training time, time per closed-loop step, bytes of the learned state
=======  ===================================================================================
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..runner.budget import Laps
from ..runner.protocol import (
    METHODS,
    InputNoise,
    SensorNoise,
    fit_method,
    learned_bytes,
    measure,
    one_step,
    order_tolerance,
    single_threaded_numba,
    teach_eight,
    unit_seeds,
)
from ..settings import StudySettings

__all__ = ["dynamic_unit", "kinematic_unit", "n_training_pairs"]

#: The tables a kinematic trial fills (E2_each_pass: the crossing recorded at each pass;
#: E3_one_step / E3_delay_line: E3's other readings; E4_sigma0: other Gaussian widths).
UNIT_TABLES = (
    "E2",
    "E2_each_pass",
    "E3",
    "E3_one_step",
    "E3_delay_line",
    "E4",
    "E4_sigma0",
    "E5",
    "E6_training",
    "E6_tracking",
    "E7",
)

#: Index of the robot's base joint (joint 1) in a state vector (E5).
BASE_JOINT = 0


def n_training_pairs(trajectory: np.ndarray, memory: int) -> int:
    """Training pairs of a closed trajectory (8 for a 9-state eight, whatever the memory).

    Parameters
    ----------
    trajectory : ndarray, shape (n_states, n_dims)
        Closed (last state = first); the delay line wraps (:func:`vqtam.delay_embed`).
    memory : int
    """
    from ...memory import delay_embed

    return len(delay_embed(trajectory, memory, cyclic=True)[0])


def _reproduce(model: Any, plant: Any, n_steps: int):
    from ...robot import reproduce

    return reproduce(model, plant, model.start_histories_[0], n_steps)


def _kinematic(settings: StudySettings, seed: int, std_deg: float | None = None):
    from ...robot import KinematicPuma

    std = settings.tracking_std_deg if std_deg is None else std_deg
    return KinematicPuma(tracking_std_deg=std, random_state=seed)


def _fit(taught, params, seed):
    return fit_method("VQTAM", taught, params, seed)


def kinematic_unit(settings: StudySettings, eight_index: int, seed: int) -> dict[str, Any]:
    """Every kinematic-PUMA experiment for one eight and one seed.

    Parameters
    ----------
    settings : StudySettings
    eight_index : int
        Index into :func:`vqtam.robot.figure_eights`.
    seed : int
        0 .. settings.n_seeds - 1.

    Returns
    -------
    dict
        ``"E2"``, ``"E3"``, ``"E4"``, ``"E5"``, ``"E6_training"``, ``"E6_tracking"``,
        ``"E7"``: lists of records (radians; E7 holds wall-clock times); ``"traces"``: for
        seed 0, the closed-loop runs of memory 1 and 2 (joints, end-effector positions) for the
        figures of E1, else empty.
    """
    from ...robot import figure_eights

    with single_threaded_numba():
        laps = Laps()
        eight = figure_eights()[eight_index]
        seeds = unit_seeds(settings.base_seed, eight_index, seed)
        tol = order_tolerance(eight)
        base = {"eight": eight.name, "seed": seed}
        params = settings.model_params
        n = settings.n_steps
        out: dict[str, Any] = {k: [] for k in UNIT_TABLES}
        out["traces"] = {}
        taught = teach_eight(eight, settings.tracking_std_deg, seeds.teach)

        def run(model, std_deg=None, taught_=taught):
            log = _reproduce(model, _kinematic(settings, seeds.plant, std_deg), n)
            return log, measure(log, eight, taught_, tol)

        # E1 / E2: memory order ------------------------------------------------------
        paper_model = None
        for memory in settings.memories:
            t0 = time.perf_counter()
            model = _fit(taught, {**params, "memory": memory}, seeds.train)
            fit_s = time.perf_counter() - t0
            log, m = run(model)
            out["E2"].append({**base, "memory": memory, **m})
            if memory == params["memory"]:
                paper_model, paper_fit_s, paper_log = model, fit_s, log
            if seed == 0 and memory in (1, 2):
                out["traces"][memory] = {
                    "joints": log.trajectory(include_start=True),
                    "setpoints": log.setpoints.copy(),
                    "ee": log.ee_positions.copy(),
                }
        laps.lap("E1/E2 memory")
        if settings.each_pass:  # the crossing recorded at each pass (paired teaching)
            taught_p = teach_eight(eight, settings.tracking_std_deg, seeds.teach, "each pass")
            for memory in settings.each_pass_memories or settings.memories:
                model = _fit(taught_p, {**params, "memory": memory}, seeds.train)
                _, m = run(model, taught_=taught_p)
                out["E2_each_pass"].append({**base, "memory": memory, **m})
        if paper_model is None:  # the paper's memory is not on the grid
            t0 = time.perf_counter()
            paper_model = _fit(taught, params, seeds.train)
            paper_fit_s = time.perf_counter() - t0
            paper_log, _ = run(paper_model)

        laps.lap("E1/E2 memory, crossing at each pass")

        # E3: input noise, three methods, paired noise ----------------------------------
        models = {"VQTAM": paper_model}
        fit_times = {"VQTAM": paper_fit_s}
        for method in METHODS:
            if method != "VQTAM":
                t0 = time.perf_counter()
                models[method] = fit_method(method, taught, params, seeds.train)
                fit_times[method] = time.perf_counter() - t0
        clean_logs = {"VQTAM": paper_log}
        for var_deg2 in settings.noise_variances_deg2:
            std = float(np.deg2rad(np.sqrt(var_deg2)))
            for method, model in models.items():
                if var_deg2 == 0:
                    if method not in clean_logs:
                        clean_logs[method] = _reproduce(
                            model, _kinematic(settings, seeds.plant), n
                        )
                    log = clean_logs[method]
                    m = measure(log, eight, taught, tol)
                else:
                    _, m = run(InputNoise(model, std, seeds.noise))
                rec = {**base, "method": method, "variance_deg2": var_deg2}
                out["E3"].append({**rec, **m})
                if not settings.e3_readings:
                    continue
                # the same draws (seed) for every method, one set rescaled across variances
                noisy = InputNoise(model, std, seeds.noise)
                out["E3_one_step"].append({**rec, **one_step(noisy, eight, taught, tol, n)})
                if var_deg2 > 0:
                    _, m = run(SensorNoise(model, std, seeds.noise))
                out["E3_delay_line"].append({**rec, **m})

        laps.lap("E3 noise (three readings)")

        # E4 / E5: epochs and neighbourhood ---------------------------------------------
        pairs = n_training_pairs(taught, params["memory"])
        for nbh in ("gaussian", "bubble"):
            for epochs in settings.epochs:
                model = _fit(
                    taught, {**params, "neighborhood": nbh, "n_iter": epochs * pairs}, seeds.train
                )
                log, m = run(model)
                rec = {**base, "neighborhood": nbh, "epochs": epochs, "n_iter": epochs * pairs}
                one = one_step(model, eight, taught, tol, n)["nrmse_setpoints"]
                out["E4"].append({**rec, "sigma0": params["sigma0"], **m, "nrmse_one_step": one})
                if epochs in settings.e5_epochs:
                    desired = np.vstack([eight.cycle[:1], eight.desired(log.n_steps)])
                    retrieved = np.concatenate(
                        [taught[:1, BASE_JOINT], log.setpoints[:, BASE_JOINT]]
                    )
                    for step in range(len(retrieved)):
                        out["E5"].append(
                            {
                                **rec,
                                "step": step,
                                "desired": float(desired[step, BASE_JOINT]),
                                "retrieved": float(retrieved[step]),
                            }
                        )

        laps.lap("E4/E5 epochs")

        # E4: the Gaussian's width convention (sigma0 against the bubble's radius) -------
        for sigma0 in settings.gaussian_sigma0s:
            for epochs in settings.gaussian_sigma0_epochs:
                p = {**params, "neighborhood": "gaussian", "sigma0": sigma0}
                model = _fit(taught, {**p, "n_iter": epochs * pairs}, seeds.train)
                _, m = run(model)
                one = one_step(model, eight, taught, tol, n)["nrmse_setpoints"]
                out["E4_sigma0"].append(
                    {
                        **base,
                        "neighborhood": "gaussian",
                        "sigma0": sigma0,
                        "epochs": epochs,
                        "n_iter": epochs * pairs,
                        **m,
                        "nrmse_one_step": one,
                    }
                )

        laps.lap("E4 Gaussian widths")

        # E6: training parameters one at a time, and tracking noise ------------------------
        paper_metrics = measure(paper_log, eight, taught, tol)
        factor = settings.training_rule_factor
        for name, values in settings.training_grid:
            ref = params[name]
            for value in values:
                if value == ref:
                    m = paper_metrics
                else:
                    _, m = run(_fit(taught, {**params, name: value}, seeds.train))
                in_rule = ref / factor - 1e-12 <= value <= ref * factor + 1e-12
                out["E6_training"].append(
                    {
                        **base,
                        "parameter": name,
                        "value": value,
                        "paper_value": ref,
                        "in_rule": bool(in_rule),
                        **m,
                    }
                )
        for std_deg in settings.tracking_grid_deg:
            if std_deg == settings.tracking_std_deg:
                m = paper_metrics
            else:
                taught_s = teach_eight(eight, std_deg, seeds.teach)
                model = _fit(taught_s, params, seeds.train)
                _, m = run(model, std_deg, taught_s)
            out["E6_tracking"].append(
                {
                    **base,
                    "tracking_std_deg": std_deg,
                    "in_rule": bool(std_deg <= settings.tracking_rule_max_deg),
                    **m,
                }
            )

        # E7: costs -----------------------------------------------------------------------
        if seed < settings.cost_seeds:
            for method, model in models.items():
                log = clean_logs[method]
                out["E7"].append(
                    {
                        **base,
                        "method": method,
                        "fit_s": fit_times[method],
                        "step_s": float(np.mean(log.model_time)) if log.n_steps else np.nan,
                        "learned_bytes": learned_bytes(model),
                        "n_training_parameters": int(type(model).n_training_parameters),
                    }
                )
        laps.lap("E6 training and tracking, E7")
        out["budget"] = laps.records({"trial": f"kinematic {eight.name} seed {seed}"})
    return out


def dynamic_unit(settings: StudySettings, eight_index: int, seed: int) -> dict[str, Any]:
    """E6 on the dynamic PUMA (``settings.plant``: dynamic or MuJoCo) for one eight and seed.

    The eight is taught on the kinematic PUMA (the protocol's teaching, same seeds as
    :func:`kinematic_unit`, so the model is the same map), then reproduced on a
    :class:`vqtam.robot.DynamicPuma` whose arm carries each of ``settings.robot_conditions``
    while its computed-torque controller knows only the nominal robot. For seed 0 of the
    eight ``settings.figure_eight`` the conditions named in ``settings.settle_check`` are
    rerun with the plant's default timing
    (1 s per setpoint, moving for 0.7 s) to show that the study's shorter settle time is
    enough.

    Returns
    -------
    dict
        ``"E6_robot"``: one record per condition; ``"settle_check"``: the reruns.
    """
    from ...robot import figure_eights, make_plant

    with single_threaded_numba():
        laps = Laps()
        eight = figure_eights()[eight_index]
        seeds = unit_seeds(settings.base_seed, eight_index, seed)
        tol = order_tolerance(eight)
        taught = teach_eight(eight, settings.tracking_std_deg, seeds.teach)
        model = _fit(taught, settings.model_params, seeds.train)
        base = {"eight": eight.name, "seed": seed}
        out: dict[str, list] = {"E6_robot": [], "settle_check": []}
        for cond in settings.robot_conditions:
            timings = [(settings.settle_time, settings.move_fraction, "E6_robot")]
            if (
                seed == 0
                and eight_index == settings.figure_eight
                and cond.name in (settings.settle_check)
            ):
                timings.append((1.0, 0.7, "settle_check"))
            for settle, fraction, key in timings:
                extra = {"random_state": seeds.plant} if settings.plant == "mujoco" else {}
                plant = make_plant(
                    settings.plant,
                    q0=eight.joints[0],
                    settle_time=settle,
                    move_fraction=fraction,
                    **extra,
                    **cond.kwargs(),
                )
                log = _reproduce(model, plant, settings.dynamic_steps)
                out[key].append(
                    {
                        **base,
                        "condition": cond.name,
                        "in_rule": cond.in_rule,
                        "settle_time": settle,
                        "move_fraction": fraction,
                        **measure(log, eight, taught, tol),
                    }
                )
        laps.lap(f"E6 {settings.plant_name}")
        out["budget"] = laps.records({"trial": f"{settings.plant} {eight.name} seed {seed}"})
    return out
