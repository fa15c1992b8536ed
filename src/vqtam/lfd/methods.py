r"""The methods compared on LASA: a registry of names -> adapters with one small interface.

Every adapter learns from a list of demonstrations and reproduces a new one from its start:

- ``fit(demos, random_state=None)``: ``demos`` a list of arrays of shape (n_states, 2), all of
  the same length (resampled), millimetres;
- ``n_start``: how many first states of the new demonstration it is given (the operator places
  the pen there; 2 for a memory-2 delay line, 1 for the time-indexed primitives);
- ``reproduce(start, n_states) -> (n_states, 2)``: the reproduction, starting with ``start``;
- ``settings() -> dict``: what the report prints about it.

Two families:

**Autoregressive** (:class:`Autoregressive`): any model with the project's model interface
(``fit(trajectories)``, ``rollout(initial_history, n_steps)``, ``memory``), such as
:class:`vqtam.TrajectoryModel` or ``vqtam.baselines.LookupTable``. It runs without a clock: the
next state is predicted from the last ``memory`` states and fed back (the paper's Fig. 2). The
state is the position with its velocity appended, ``s(t) = [y(t), g (y(t) - y(t-1))]``
(velocity gain g in samples): the LASA demonstrations start and end at rest, and on positions
alone a prototype whose successor is closer to itself than to the next prototype is a fixed
point, so plain VQTAM stops where the pen moves slowly; the velocity part tells a state that is
about to move from one at rest. The adapter needs only the model class: an entry whose class
(or option) is not there yet raises :class:`MethodUnavailable`, and the benchmark skips it with
a note.

**Time-indexed** primitives, driven by a phase from 0 to 1 over the demonstration's duration
(they know when the movement ends): DMP and ProMP (``movement_primitives``, Fabisch 2024) and
GMR (``gmr``, Calinon et al. 2007) on (t, x, y). GMR-DS (``"gmr-ds"``) is GMR used as an
autonomous dynamical system, x -> x(t+1) - x(t), integrated from the start (the estimator that
SEDS makes stable), the autonomous peer of VQTAM among the classic methods.

Each family is a module: :mod:`~vqtam.lfd.autoregressive`, :mod:`~vqtam.lfd.primitives` (DMP,
ProMP), :mod:`~vqtam.lfd.gmr_methods` (GMR, GMR-DS), on the shared interface and checks of
:mod:`~vqtam.lfd.adapter`; this module is the registry.

To add a method: one line in :data:`METHODS`, name -> a zero-argument factory (usually a
``functools.partial`` of an adapter class).
"""

from __future__ import annotations

import functools
from typing import Any

from .adapter import LfdMethod, MethodUnavailable
from .autoregressive import Autoregressive
from .gmr_methods import GMRDSMethod, GMRMethod
from .primitives import DMPMethod, ProMPMethod

__all__ = [
    "DEFAULT_METHODS",
    "METHODS",
    "VQTAM_SETTINGS",
    "Autoregressive",
    "DMPMethod",
    "GMRDSMethod",
    "GMRMethod",
    "LfdMethod",
    "MethodUnavailable",
    "ProMPMethod",
    "make_method",
]


#: The VQTAM model used by every VQTAM entry: memory 2 on [position, 10 x velocity] states
#: (chosen on a validation split, see docs/lfd.md) with consecutive taps, and the map sized
#: from the data as the library's and the CLI's default (``preset="data"``,
#: :func:`vqtam.sizing.data_sizes`: 3 neurons per training state, sigma0 5, 300 epochs), a map
#: the model does not warn about (no MapSizeWarning: it has a neuron for every state).
VQTAM_SETTINGS: dict[str, Any] = {
    "memory": 2,
    "lag": 1,
    "preset": "data",
}

_P = functools.partial
_TM = "vqtam.trajectory:TrajectoryModel"
_LT = "vqtam.baselines:LookupTable"

#: Method name -> zero-argument factory of an adapter. One line per method.
METHODS: dict[str, Any] = {
    "vqtam": _P(Autoregressive, _TM, label="VQTAM", **VQTAM_SETTINGS),
    "vqtam-llm": _P(Autoregressive, _TM, label="VQTAM-LLM", output="llm", **VQTAM_SETTINGS),
    "vqtam-ksom": _P(Autoregressive, _TM, label="VQTAM-KSOM", output="ksom", **VQTAM_SETTINGS),
    "lookup-table": _P(Autoregressive, _LT, label="look-up table", memory=2, seeded=False),
    "dmp": _P(DMPMethod, n_weights_per_dim=20),
    "promp": _P(ProMPMethod, n_weights_per_dim=15),
    "gmr": _P(GMRMethod, n_components=10),
    "gmr-ds": _P(GMRDSMethod, n_components=5),
}

#: What ``vqtam bench-lfd`` runs by default: every registered method.
DEFAULT_METHODS: tuple[str, ...] = tuple(METHODS)


def make_method(name: str) -> LfdMethod:
    """A fresh adapter for a registered method name.

    Raises
    ------
    ValueError
        For a name not in :data:`METHODS`; the message lists them.
    MethodUnavailable
        If the method's class or library is not there (yet).
    """
    from .data import unknown_names

    if not isinstance(name, str):
        raise TypeError(f"name must be a method name (str), got {type(name).__name__}")
    message = unknown_names([name], METHODS)
    if message:
        raise ValueError(f"method: {message}")
    method = METHODS[name]()
    method.check()
    return method
