"""Compile the study's numba kernels once, split over the worker processes, before the trials.

On a first run (empty numba cache, e.g. after ``pip install``) every worker process would
compile every kernel it meets: two workers, twice the compilation (about 7.7 s of CPU each on
the 2-core test machine, :mod:`vqtam.study.runner.budget`'s "numba compilation" row). Run first, as
their own round of tasks, :data:`GROUPS` compile disjoint sets of the study's kernels in
parallel, one group per worker, and write numba's cache (``cache=True``); the trials then
load the kernels from the cache (milliseconds). With a warm cache a group costs one small fit
and two closed-loop steps.

=============  ==============================================================================
``"winner"``   the paper's VQTAM: online training (:func:`vqtam.som.kernels._online_train`
               and what it calls), the compiled winner fast path, the one-row predictor
               (E3's and E4's one-step readings); the look-up table and CTH
``"llm"``      VQTAM with the local-linear output (E9): its training and its fast path; the
               dynamic PUMA's move (:mod:`vqtam.robot.plants.rne_kernel`, E6)
=============  ==============================================================================
"""

from __future__ import annotations

import numpy as np

__all__ = ["GROUPS", "compile_group"]

#: The kernel groups, one task each (see the module docstring).
GROUPS = ("winner", "llm")


def compile_group(name: str) -> dict:
    """Run the smallest study-shaped work that compiles group ``name``'s kernels.

    The same code paths and argument types as the trials (:func:`vqtam.study.runner.protocol.
    fit_method`, :func:`vqtam.robot.reproduce` on the kinematic PUMA, one thread), so that
    the compiled signatures are the ones the trials ask for.

    Returns
    -------
    dict
        Empty (a task's result: no tables).
    """
    from ...robot import KinematicPuma, figure_eights, reproduce
    from ..settings import PAPER_MODEL
    from .protocol import fit_method, one_step, order_tolerance, single_threaded_numba, teach_eight

    if name not in GROUPS:
        raise ValueError(f"name must be one of {', '.join(GROUPS)}, got {name!r}")
    with single_threaded_numba():
        eight = figure_eights()[0]
        taught = teach_eight(eight, 0.5, 0)
        params = {**PAPER_MODEL, "n_iter": 16}
        methods = [("VQTAM", {})] if name == "winner" else [("VQTAM", {"output": "llm"})]
        if name == "winner":
            methods += [("LookupTable", {}), ("CTH", {})]
        for method, extra in methods:
            model = fit_method(method, taught, {**params, **extra}, 0)
            plant = KinematicPuma(tracking_std_deg=0.5, random_state=0)
            reproduce(model, plant, np.asarray(model.start_histories_[0]), 2)
            if name == "winner" and method == "VQTAM":  # the one-row predictor (one-step)
                one_step(model, eight, taught, order_tolerance(eight), 2)
        if name == "llm":  # E6's plant: two ticks of the compiled move
            from ...robot import DynamicPuma

            arm = DynamicPuma(settle_time=0.002, q0=eight.joints[0])
            arm.command(eight.joints[1])
    return {}
