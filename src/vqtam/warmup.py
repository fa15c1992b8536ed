"""Compile the numba kernels once, ahead of the first real run: ``vqtam warmup``.

numba compiles a kernel at its first call and caches the machine code on disk (next to the
installed modules, ``__pycache__``), so only the very first run after an install pays the
compilation: tens of seconds for the paper study. :func:`warm_up` pays it on purpose, on tiny
inputs, for the kernels of every extra that is installed:

- core (always): the fast paths of the three outputs (winner, LLM, KSOM) with both
  neighbourhoods, the validated one-row predictor, the batch map (with its pruned pass) and the
  screened winner search;
- ``robot``: the arm-skeleton kernels of the collision checks
  (:mod:`vqtam.robot.safety.collision`) and the dynamic plant's move
  (:mod:`vqtam.robot.plants.move_kernel`: recursive Newton-Euler, controller and solve);
- ``lfd``: the dynamic-time-warping distance of the LASA benchmark.

The ``./run`` bootstrap calls ``vqtam warmup`` after installing; ``pip`` users run it once
themselves (the README gives the timings with and without it). Running it again only loads the
cached code (a few seconds).
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable

import numpy as np

from ._extras import _installed, packages

__all__ = ["STEPS", "steps_for_installed", "warm_up"]


def _outputs() -> None:
    from vqtam import TrajectoryModel
    from vqtam.sizing import MapSizeWarning

    t = np.linspace(0.0, 2.0 * np.pi, 25)
    q = np.column_stack([np.sin(t), np.sin(t) * np.cos(t)])
    for output in ("winner", "llm", "ksom"):
        for neighborhood in ("bubble", "gaussian"):
            with warnings.catch_warnings():  # a map kept small on purpose: it only compiles
                warnings.simplefilter("ignore", MapSizeWarning)
                model = TrajectoryModel(
                    memory=2, output=output, neighborhood=neighborhood, n_neurons=20, n_iter=200
                ).fit(q, cyclic=True)
            model.rollout(model.start_histories_[0], 3)
            model.predict_next(q[:2])  # the validated one-row kernel
            fast = model.fast_path()
            fast.reset(model.start_histories_[0])
            fast.step(q[0])
            fast.feedback()


def _batch() -> None:
    from vqtam import VQTAM
    from vqtam.som import pruned

    X = np.random.default_rng(0).random((3000, 6))
    VQTAM(n_neurons=(4, 4), sigma0=2, n_iter=2, algorithm="batch").fit(X, X[:, :1])
    # the pruned batch pass compiles when a probe first finds blocks to skip (smooth data):
    # force it once, whatever these random rows would decide
    saved, pruned.PRUNE_BELOW = pruned.PRUNE_BELOW, 2.0
    try:
        VQTAM(n_neurons=(8, 8), sigma0=2, n_iter=2, algorithm="batch").fit(X, X[:, :1])
    finally:
        pruned.PRUNE_BELOW = saved


def _search() -> None:
    from vqtam.som.train import find_winners

    X = np.random.default_rng(0).random((3000, 6))
    W = X[:256]  # enough neurons and rows for the screened search, still quick
    find_winners(W, X, np.arange(6), np.ones(6))
    find_winners(W, X[:10], np.arange(6), np.ones(6))


def _collision() -> None:
    from vqtam.robot.safety.collision import _dh_origins, _sweep_dh

    n = 6
    z = np.zeros(n)
    dh = (z, z, np.ones(n), z, z, np.eye(4), np.eye(4))  # a, d, cos, sin, offset, base, tool
    out = np.empty((n + 2, 3))
    _dh_origins(z, *dh, out)
    weights = np.ascontiguousarray(np.eye(n + 2)[1:])
    kinds = np.zeros(3, dtype=np.int64)  # one of each kind: floor, sphere, box
    kinds[1], kinds[2] = 1, 2
    pars = np.zeros((3, 6))
    pars[0, 0] = -1.0
    _sweep_dh(z, z + 0.1, 2, *dh, weights, kinds, pars, 0.01)


def _dynamic() -> None:
    from vqtam.robot.plants.move_kernel import simulate_move
    from vqtam.robot.plants.rigid_body import perturbed_arm
    from vqtam.robot.plants.rne_kernel import arm_table

    table = arm_table(perturbed_arm("Puma560"))
    n = table.links.shape[0]
    z, ones = np.zeros((2, n)), np.ones(n)
    for computed_torque in (True, False):  # one compilation: the flag is a value, not a type
        state = (np.zeros(n), np.zeros(n), (z, z, z), np.zeros(n), np.zeros(n))
        simulate_move(table, table, ones, ones, 1e-3, computed_torque, ones, *state, True)


def _dtw() -> None:
    from vqtam.lfd.metrics import dtw_distance

    a = np.random.default_rng(0).random((5, 2))
    dtw_distance(a, a[::-1])


#: (what, extra or None for the core, function) of every warm-up step, in order.
STEPS: tuple[tuple[str, str | None, Callable[[], None]], ...] = (
    ("trajectory outputs", None, _outputs),
    ("batch map", None, _batch),
    ("winner search", None, _search),
    ("collision checks", "robot", _collision),
    ("dynamic plant", "robot", _dynamic),
    ("DTW distance", "lfd", _dtw),
)


def steps_for_installed() -> list[tuple[str, str | None, Callable[[], None]]]:
    """The steps of :data:`STEPS` whose extra is installed (the core's always)."""
    return [
        s for s in STEPS if s[1] is None or all(_installed(module) for module, _ in packages(s[1]))
    ]


def warm_up(progress: bool = True, stream=None) -> float:
    """Compile (or load from numba's cache) every kernel the installed extras use.

    Parameters
    ----------
    progress : bool, default=True
        Report each step: a tqdm bar when tqdm is installed, else one line per step.
    stream : file, optional
        Where the progress goes (default standard error).

    Returns
    -------
    float
        Wall time, seconds.
    """
    stream = sys.stderr if stream is None else stream
    steps = steps_for_installed()
    start = time.perf_counter()
    bar = None
    if progress:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            bar = tqdm(total=len(steps), desc="vqtam warmup", unit="step", file=stream)
    for k, (what, extra, step) in enumerate(steps, 1):
        where = "core" if extra is None else extra
        if bar is not None:
            bar.set_postfix_str(f"{where}: {what}")
        t0 = time.perf_counter()
        step()
        if bar is not None:
            bar.update(1)
        elif progress:
            print(
                f"vqtam warmup: [{k}/{len(steps)}] {where}: {what} "
                f"({time.perf_counter() - t0:.1f} s)",
                file=stream,
                flush=True,
            )
    if bar is not None:
        bar.close()
    return time.perf_counter() - start
