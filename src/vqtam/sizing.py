"""Map sizes from the data, the paper's preset, and what to say when a map is too small.

The paper's settings (section 4: a 50-neuron chain, eta0 = 0.9, sigma0 = 25, T = 5000, the
bubble neighbourhood, consecutive taps) suit its 8-state eights; longer trajectories need a map
that grows with them (the hyper-parameter guide of docs/core.md, measured by
``examples/hyperparameter_guide.py``). :func:`data_sizes` gives those sizes for a training set
of ``n_states`` transitions; :data:`PAPER` is the paper's configuration, the preset
``TrajectoryModel(preset="paper")`` (or ``TrajectoryModel.paper()``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "EPOCHS",
    "NEURONS_PER_STATE",
    "PAPER",
    "PRESETS",
    "SIGMA0",
    "MapSizeWarning",
    "data_sizes",
    "map_size_problem",
    "sizing_hint",
]

#: The presets of :class:`vqtam.TrajectoryModel`: sizes from the data, or the paper's.
PRESETS = ("data", "paper")

#: The paper's configuration (section 4), with consecutive taps (lag 1).
PAPER: dict[str, Any] = {
    "n_neurons": 50,
    "neighborhood": "bubble",
    "eta0": 0.9,
    "sigma0": 25.0,
    "n_iter": 5000,
}

#: Neurons per training state (the guide: 1 per state never reproduces reliably; with 2, two
#: branches of a crossing can end on one neuron on a few generated eights in a hundred:
#: ``benchmarks/bench_sizing.py``).
NEURONS_PER_STATE = 3
#: A fixed initial neighbourhood width, lattice units (the guide: not half the map).
SIGMA0 = 5.0
#: Passes over the training pairs: n_iter = EPOCHS x n_states (the guide: 300 epochs reach
#: 0.01 deg on an 8-state eight, 100 epochs 0.4 deg).
EPOCHS = 300
#: Bounds of the data-sized chain (at least 10 neurons; at most 2000 keeps training in seconds).
MIN_NEURONS, MAX_NEURONS = 10, 2000


def data_sizes(n_states: int, n_neurons: Any = None) -> dict[str, Any]:
    """``n_neurons``, ``sigma0`` and ``n_iter`` for ``n_states`` training transitions.

    Parameters
    ----------
    n_states : int
        Training pairs (the transitions the map must learn, every trajectory together).
    n_neurons : int or tuple, optional
        A map size the user gave; sigma0 is then capped at a quarter of its extent.

    Returns
    -------
    dict
        ``{"n_neurons": NEURONS_PER_STATE * n_states (clipped to [10, 2000]),
        "sigma0": min(5, extent / 4), "n_iter": EPOCHS * n_states}``.
    """
    if n_neurons is None:
        n_neurons = int(np.clip(NEURONS_PER_STATE * n_states, MIN_NEURONS, MAX_NEURONS))
        extent = n_neurons
    else:
        extent = max(n_neurons) if isinstance(n_neurons, (tuple, list)) else int(n_neurons)
    return {
        "n_neurons": n_neurons,
        "sigma0": float(min(SIGMA0, max(1.0, extent / 4))),
        "n_iter": int(EPOCHS * max(1, n_states)),
    }


def sizing_hint(model: Any) -> str:
    """One sentence on whether ``model``'s map is large enough for what it learned.

    For the novelty stop at the start of a run (the robot supervisor appends it): the map is
    judged against the guide (about :data:`NEURONS_PER_STATE` neurons per training state, a
    sigma0 of about :data:`SIGMA0` and about :data:`EPOCHS` epochs). Empty for a model without
    a map.
    """
    est = getattr(model, "estimator_", None)
    seqs = getattr(model, "training_sequences_", None)
    if est is None or not seqs or not hasattr(est, "lattice_"):
        return ""
    n_states = int(sum(len(s) for s in seqs))
    n = int(est.lattice_.n_neurons)
    epochs = float(est.n_iter_) / max(1, n_states)
    want = NEURONS_PER_STATE * n_states
    per = n / max(1, n_states)
    problems = []
    if n < want:
        problems.append(f"{n} neurons for {n_states} training states ({per:.1f} per state)")
    if float(est.sigma0) > max(SIGMA0, n / 4):
        problems.append(f"sigma0={est.sigma0:g} (half the map or more)")
    if epochs < EPOCHS / 3:
        problems.append(f"n_iter={est.n_iter_} ({epochs:.0f} epochs)")
    if not problems:
        return (
            f"the map fits the trajectory ({n} neurons for {n_states} states): the measured "
            "start is far from the learned one; start from model.start_histories_ or raise "
            "the supervisor's novelty_margin"
        )
    return (
        f"the map is too small for the trajectory: {', '.join(problems)}; refit with "
        f"TrajectoryModel() (sizes from the data) or n_neurons >= {want}, "
        f"sigma0={SIGMA0:g}, n_iter >= {EPOCHS * n_states}"
    )


class MapSizeWarning(UserWarning):
    """A trajectory model's map is too small for its data (see :func:`map_size_problem`)."""


#: A quantisation error above this fraction of the median distance between successive
#: training inputs puts neighbouring windows on one neuron: the rollout repeats states.
SPACING_FRACTION = 0.5


def _input_gaps(seq: np.ndarray, memory: int, lag: int, cyclic: bool) -> np.ndarray:
    """||x_in(t + 1) - x_in(t)|| for the windows of one sequence (eq. 12), from its steps.

    Tap k of x_in(t + 1) - x_in(t) is the step theta(t + 1 - k lag) - theta(t - k lag), so the
    squared gap is the sum of ``memory`` squared steps ``lag`` apart; no embedding is built.
    """
    if cyclic:
        sq = np.sum((np.roll(seq, -1, axis=0) - seq) ** 2, axis=1)
        return np.sqrt(sum(np.roll(sq, k * lag) for k in range(memory)))
    sq = np.sum(np.diff(seq, axis=0) ** 2, axis=1)
    span = (memory - 1) * lag
    t = np.arange(span, len(sq))
    return np.sqrt(sum(sq[t - k * lag] for k in range(memory)))


def map_size_problem(model: Any, *, cli: bool = False) -> str:
    """One line naming what is too small in a fitted model's map, and the fix; "" if nothing.

    The map is too small for its data when

    - it has fewer neurons than training states: a winner-take-all map cannot give every
      state its own successor;
    - its quantisation error (mean distance of a training input to its winner) reaches
      :data:`SPACING_FRACTION` of the median distance between successive training inputs
      x_in(t), x_in(t + 1) (eq. 12): successive windows share a winner, and the rollout
      stands still or skips there.

    A map can still reproduce badly for other reasons (sigma0 too wide, too few epochs, a
    memory too short for a crossing: :func:`sizing_hint` and docs/core.md's guide); these two
    are what its size alone decides.

    Only the winner readout (eq. 10) is judged: its output takes at most one value per
    neuron, where a local-linear readout (``output="llm"`` or ``"ksom"``) interpolates between
    neurons and may use fewer.

    Parameters
    ----------
    model : TrajectoryModel
        Fitted (``estimator_``, ``training_sequences_``, ``memory``, ``lag_``, ``cyclic_``).
    cli : bool, default=False
        Name the fix in ``vqtam fit``'s options instead of the library's parameters.

    Returns
    -------
    str
        One line naming the problem and the fix, or "" when the map fits its data.
    """
    est = getattr(model, "estimator_", None)
    seqs = getattr(model, "training_sequences_", None)
    if est is None or not seqs or not hasattr(est, "lattice_"):
        return ""
    if getattr(est, "output", "winner") not in (None, "winner"):
        return ""
    n_states = int(sum(len(s) for s in seqs))
    n = int(est.lattice_.n_neurons)
    gaps = np.concatenate([_input_gaps(s, model.memory, model.lag_, model.cyclic_) for s in seqs])
    spacing = float(np.median(gaps)) if gaps.size else 0.0
    qe = float(est.quantization_error_)
    problems = []
    if n < n_states:
        problems.append(f"{n} neurons for {n_states} training states")
    if spacing > 0 and qe >= SPACING_FRACTION * spacing:
        problems.append(
            f"quantisation error {qe:.3g} against a spacing of {spacing:.3g} between "
            "successive inputs"
        )
    if not problems:
        return ""
    want, epochs = NEURONS_PER_STATE * n_states, EPOCHS * n_states
    fix = (
        f"run vqtam fit without --preset paper or --n-neurons (sized from the data), or give "
        f"--n-neurons {want} --n-iter {epochs}"
        if cli
        else f"fit TrajectoryModel() (sized from the data), or give n_neurons >= {want} and "
        f"n_iter >= {epochs}"
    )
    return (
        f"the map is too small for its data ({'; '.join(problems)}): the rollout will repeat "
        f"or skip states; {fix}"
    )
