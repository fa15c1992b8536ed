"""The protocol shared by every experiment: teach on the plant, train, reproduce, measure.

As in the paper (sections 3.1 and 4):

1. **Teach.** The operator walks the PUMA through the 9 states of an eight
   (:func:`vqtam.robot.loop.teach` on a :class:`vqtam.robot.KinematicPuma` with tracking noise);
   the *recorded* states, tracking error included, are the training trajectory.
2. **Train** a model on the recorded eight as a closed (cyclic) sequence: 8 training pairs.
3. **Reproduce** in closed loop (:func:`vqtam.robot.reproduce`, the paper's Fig. 2) from the
   operator's initial state (``model.start_histories_[0]``: the window that ends at the
   crossing, state 0): the model predicts the setpoint, the plant moves to a neighbourhood
   of it, the measured joints are fed back.
4. **Measure** (:func:`measure`): eq. 14 (:func:`vqtam.nrmse`) of the reproduction against the
   states the eight calls for, and whether the states come in the eight's order.

This module holds steps 1 and 2 and the seeds; the measures are
:mod:`~vqtam.study.runner.protocol_measure`'s, the input-noise wrappers of Fig. 4b
:mod:`~vqtam.study.runner.protocol_noise`'s (every name is importable from here too).

Seeds: run ``seed`` of eight ``k`` draws its four seeds (teaching noise, training, the
plant's tracking noise during reproduction, input noise) from
``numpy.random.SeedSequence(base_seed, spawn_key=(k, seed))`` (:func:`unit_seeds`). Every
condition of every experiment with the same (eight, seed) uses the same four, so comparisons
between methods, memories, noise levels or neighbourhoods are paired.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...sizing import MapSizeWarning
from .protocol_measure import (
    BETWEEN_STATES,
    ORDER_TOLERANCE_FRACTION,
    learned_bytes,
    lobes_retraced,
    measure,
    one_step,
    order_tolerance,
)
from .protocol_noise import InputNoise, SensorNoise

__all__ = [
    "BETWEEN_STATES",
    "CROSSING_PROTOCOLS",
    "METHODS",
    "ORDER_TOLERANCE_FRACTION",
    "InputNoise",
    "SensorNoise",
    "UnitSeeds",
    "fit_method",
    "learned_bytes",
    "lobes_retraced",
    "measure",
    "one_step",
    "order_tolerance",
    "single_threaded_numba",
    "teach_eight",
    "unit_seeds",
]

#: Methods compared in E3 and E7: label -> "module:Class" (VQTAM's settings come from the
#: study settings; the baselines use their defaults with the same memory).
METHODS: dict[str, str] = {
    "VQTAM": "vqtam.trajectory:TrajectoryModel",
    "LookupTable": "vqtam.baselines.lookup:LookupTable",
    "CTH": "vqtam.baselines.cth:CTH",
}


@dataclass(frozen=True)
class UnitSeeds:
    """The four seeds of one (eight, seed) run (non-negative ints)."""

    teach: int
    train: int
    plant: int
    noise: int


def unit_seeds(base_seed: int, eight_index: int, seed: int) -> UnitSeeds:
    """Seeds of run ``seed`` on eight ``eight_index`` (independent streams, reproducible).

    Returns
    -------
    UnitSeeds
        From the four children of ``SeedSequence(base_seed, spawn_key=(eight_index, seed))``.
    """
    ss = np.random.SeedSequence(int(base_seed), spawn_key=(int(eight_index), int(seed)))
    return UnitSeeds(*(int(c.generate_state(1, dtype=np.uint32)[0]) for c in ss.spawn(4)))


@contextlib.contextmanager
def single_threaded_numba() -> Iterator[None]:
    """Run the block with numba's parallel kernels on one thread (restored afterwards).

    The study runs its trials in parallel processes; inside each, the core's ``parallel=True``
    kernels (the winner search after training, ``predict_next``) would otherwise start a
    parallel region on every call, which costs milliseconds on a loaded 2-core machine (a fit
    of the paper's map: 8.7 ms with 2 threads against 3.0 ms with 1, measured here). The
    setting is thread-local and changes no result.
    """
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


#: The two teaching protocols of the crossing (E1/E2): its recorded state reused at the
#: second pass, or recorded anew there.
CROSSING_PROTOCOLS = ("once", "each pass")


def teach_eight(
    eight: Any, tracking_std_deg: float, seed: int, crossing: str = "once"
) -> np.ndarray:
    """Walk-through teaching of an eight on the kinematic PUMA.

    Parameters
    ----------
    eight : vqtam.robot.Eight
    tracking_std_deg : float
        Tracking noise of the plant, degrees per joint.
    seed : int
        The plant's noise seed.
    crossing : {"once", "each pass"}
        ``"once"``: the crossing is taught at its first pass and that recording reused at the
        second (as a pendant program stores a point once; the protocol of every experiment).
        ``"each pass"``: it is recorded again at the second pass (state 4), an independent
        noisy recording; states 0-3 and 5-7 are the same recordings as with ``"once"`` (the
        second recording is drawn after them), so the two protocols are paired.

    Returns
    -------
    ndarray, shape (9, 6)
        The recorded states, radians (the closing state 8 = state 0).
    """
    from ...robot import KinematicPuma, teach

    if crossing not in CROSSING_PROTOCOLS:
        raise ValueError(f"crossing must be one of {CROSSING_PROTOCOLS}, got {crossing!r}")
    plant = KinematicPuma(tracking_std_deg=tracking_std_deg, random_state=seed)
    taught = teach(plant, eight.joints)
    if crossing == "each pass":
        k = eight.crossing[1]
        taught = taught.copy()
        taught[k] = teach(plant, eight.joints[k : k + 1])[0]
    return taught


def _load(spec: str) -> type:
    import importlib

    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def fit_method(method: str, taught: np.ndarray, params: dict[str, Any], random_state: int):
    """Fit one of :data:`METHODS` on a taught eight (cyclic).

    Parameters
    ----------
    method : {"VQTAM", "LookupTable", "CTH"}
    taught : ndarray, shape (9, 6)
        The recorded eight, radians, last state = first.
    params : dict
        VQTAM's settings (``memory`` included); the baselines take only ``memory``.
    random_state : int
        VQTAM's training seed (the baselines are deterministic).
    """
    cls = _load(METHODS[method])
    if method == "VQTAM":
        model = cls.paper(**params, random_state=random_state)
    else:
        model = cls(memory=params["memory"])
    with warnings.catch_warnings():
        # The sweeps train coarse maps on purpose (few epochs, small maps) and measure what
        # they reproduce: the MapSizeWarning is what their tables show.
        warnings.simplefilter("ignore", MapSizeWarning)
        return model.fit(taught, cyclic=True)
