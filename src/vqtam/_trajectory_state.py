"""Persistence of :class:`vqtam.TrajectoryModel`: its state as JSON metadata and arrays, and back.

:class:`TrajectoryCodec` says what a fitted trajectory model consists of (its map's state, the
delay line, the training sequences, the context table) and rebuilds and checks a model from
it. :mod:`vqtam.io` writes and reads that state as an ``.npz`` file; a pickle holds the same
state (:func:`getstate`, the model's ``__getstate__``), so the derived arrays (the start
windows, the map's caches) are rebuilt on load in both cases, never stored.

The model's persistence methods are the functions of this room, named in its class body
(``__getstate__ = getstate``, ...), not inherited: the class says where they live.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from ._trajectory_arrival import Arrival
from ._trajectory_context import ContextTable
from ._validation import check_fitted
from .estimator import VQTAM
from .memory import history_length, start_histories

__all__ = ["TrajectoryCodec", "getstate", "setstate"]


def _json_params(params: dict) -> dict:
    own = dict(params)
    for key in ("init", "winner_mask"):  # arrays as lists in the JSON document
        if key in own and not isinstance(own[key], str):
            own[key] = np.asarray(own[key], dtype=float).tolist()
    if not isinstance(own.get("random_state", 0), (int, type(None))):
        own["random_state"] = None
    if isinstance(own.get("n_neurons"), tuple):
        own["n_neurons"] = list(own["n_neurons"])
    return own


class TrajectoryCodec:
    """What a fitted :class:`vqtam.TrajectoryModel` saves, and how it is rebuilt from it."""

    @staticmethod
    def encode(model: Any) -> tuple[dict, dict]:
        """``(meta, arrays)``: a JSON-able document and named arrays for a fitted model."""
        check_fitted(model, "estimator_")
        meta, arrays = model.estimator_._get_state()
        table = model.context_table_
        meta = {
            "memory": int(model.memory),
            "n_dims": int(model.n_dims_),
            "cyclic": model.cyclic_,
            "context": model.context,
            "context_scale": table.scale,
            "lag": None if model.lag is None else int(model.lag),
            "lag_fitted": int(model.lag_),
            "preset": model.preset,
            "params": _json_params(model.params),
            "estimator": meta,
            "n_sequences": len(model.training_sequences_),
        }
        for i, s in enumerate(model.training_sequences_):
            arrays[f"sequence_{i}"] = s
        return meta, arrays

    @staticmethod
    def decode(cls: type, meta: dict, arrays: dict) -> Any:
        """A fitted ``cls`` (TrajectoryModel) from :meth:`encode`'s output, checked."""
        est = VQTAM._from_state(meta["estimator"], arrays)
        if "params" in meta:  # the parameters as given (files before lag and presets: all)
            params = dict(meta["params"])
        else:
            params = dict(est.get_params(deep=False))
        if isinstance(params.get("n_neurons"), list):
            params["n_neurons"] = tuple(params["n_neurons"])
        model = cls(
            memory=int(meta["memory"]),
            context=meta["context"],
            lag=meta.get("lag", 1),
            preset=meta.get("preset", "paper"),
            **params,
        )
        n_seq = int(meta["n_sequences"])
        model.estimator_ = est
        model.vqtam_params_ = est.get_params(deep=False)
        model.context_table_ = ContextTable(meta["context_scale"], n_seq)
        model.n_dims_ = int(meta["n_dims"])
        model.n_features_in_ = model.n_dims_
        model.cyclic_ = bool(meta["cyclic"])
        model.lag_ = int(meta.get("lag_fitted", 1))
        model.n_history_ = history_length(model.memory, model.lag_)
        seqs = [np.asarray(arrays[f"sequence_{i}"], dtype=float) for i in range(n_seq)]
        model.training_sequences_ = seqs
        model.start_histories_ = start_histories(seqs, model.n_history_, model.cyclic_)
        n_ctx = model.context_table_.width
        if est.n_features_in_ != model.memory * model.n_dims_ + n_ctx:
            raise ValueError(
                f"model file is inconsistent: {est.n_features_in_} inputs for memory "
                f"{model.memory}, {model.n_dims_} dimensions and {n_ctx} context labels"
            )
        model.arrival_ = Arrival.of(model)  # derived: rebuilt from the map and the sequences
        return model

    @classmethod
    def pickled(cls, model: Any) -> dict:
        """The pickle state of a fitted model: :meth:`encode`'s, with the parameters as given."""
        return {"_vqtam_state": cls.encode(model), "_params": model.get_params(deep=False)}

    @classmethod
    def unpickle(cls, model: Any, state: dict) -> bool:
        """Restore ``model`` in place from :meth:`pickled`'s state; False for another state
        (an unfitted model's plain ``__dict__``)."""
        if "_vqtam_state" not in state:
            return False
        fitted = cls.decode(type(model), *state["_vqtam_state"])
        model.__dict__.update(fitted.__dict__)
        model.__dict__.update(state["_params"])  # random_state and arrays exactly as given
        return True


def getstate(model: Any) -> dict:
    """``__getstate__`` of a trajectory model: a fitted one pickles what the .npz file holds
    (:meth:`TrajectoryCodec.pickled`), derived arrays rebuilt on load; an unfitted one its
    parameters (scikit-learn's state)."""
    if "estimator_" not in model.__dict__:
        return BaseEstimator.__getstate__(model)
    return TrajectoryCodec.pickled(model)


def setstate(model: Any, state: dict) -> None:
    """``__setstate__`` of a trajectory model: the inverse of :func:`getstate`."""
    if not TrajectoryCodec.unpickle(model, state):
        BaseEstimator.__setstate__(model, state)
