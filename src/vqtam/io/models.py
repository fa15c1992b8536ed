"""Saving and loading models: an uncompressed .npz with one JSON metadata entry, versioned."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._validation import describe
from .arrays import parse_metadata, read_npz
from .checks import check_loaded, check_state
from .files import atomic_open, check_input_file

FORMAT_NAME = "vqtam-model"
FORMAT_VERSION = 1
_META_KEY = "__vqtam_meta__"

#: Kinds of saved models: class name -> "module:attribute" (imported on demand).
MODEL_KINDS: dict[str, str] = {
    "VQTAM": "vqtam.estimator:VQTAM",
    "TrajectoryModel": "vqtam.trajectory:TrajectoryModel",
    "LookupTable": "vqtam.baselines.lookup:LookupTable",
    "CTH": "vqtam.baselines.cth:CTH",
}


def save_model(model, path) -> Path:
    """Save a fitted model (VQTAM, TrajectoryModel or a baseline) to ``path``.

    The file is an uncompressed .npz archive: one entry per array and one JSON document with
    the format name, its version, the model kind and every parameter. Returns the path written.
    """
    from .._version import __version__

    kind = type(model).__name__
    if kind not in MODEL_KINDS:
        raise TypeError(f"cannot save a {kind}; savable kinds: {', '.join(MODEL_KINDS)}")
    state, arrays = model._get_state()
    meta = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "vqtam_version": __version__,
        "state": state,
    }
    blob = np.frombuffer(json.dumps(meta, sort_keys=True).encode("utf-8"), dtype=np.uint8)
    payload = {_META_KEY: blob}
    for name, arr in arrays.items():
        payload[name] = np.ascontiguousarray(arr)
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **payload)
    return path


def _model_class(kind: str):
    import importlib

    module, attr = MODEL_KINDS[kind].split(":")
    return getattr(importlib.import_module(module), attr)


def load(path):
    """Load a model saved by ``save`` / :func:`save_model`.

    The file is checked before and after the model is built: array headers against the
    file's size and :data:`MAX_BYTES`, the metadata's types and ranges (:func:`check_state`),
    and the built model's weights and statistics (:func:`check_loaded`), so a file that loads
    is as valid as a freshly fitted model.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        The file is not a vqtam model, is damaged or truncated, has a format version this
        vqtam does not read, or holds values no fitted model has. The message says which.
    """
    path = check_input_file(path, "model file")
    arrays = read_npz(path, what="vqtam model file")
    if _META_KEY not in arrays:
        raise ValueError(f"{path} is not a vqtam model file (no vqtam metadata inside)")
    meta = parse_metadata(arrays.pop(_META_KEY), path)
    if meta.get("format") != FORMAT_NAME:
        raise ValueError(
            f"{path} is not a vqtam model file (format {describe(meta.get('format'))})"
        )
    version = meta.get("format_version")
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise ValueError(
            f"{path} has model format version {describe(version)}; this vqtam reads version "
            f"{FORMAT_VERSION} (saved by vqtam {describe(meta.get('vqtam_version', '?'))})"
        )
    kind = meta.get("kind")
    if not isinstance(kind, str) or kind not in MODEL_KINDS:
        raise ValueError(f"{path} holds an unknown model kind {describe(kind)}")
    state = meta.get("state")
    if not isinstance(state, dict):
        raise ValueError(f"{path} is damaged: its 'state' is {describe(state)}, not an object")
    check_state(state, arrays, path)
    try:
        model = _model_class(kind)._from_state(state, arrays)
    except KeyError as exc:
        raise ValueError(f"{path} is damaged: missing entry {exc}") from None
    except (TypeError, IndexError, ValueError, AttributeError, OverflowError) as exc:
        text = str(exc).replace("model file is inconsistent", "inconsistent")
        raise ValueError(f"{path} is damaged: {text}") from None
    check_loaded(model, path)
    return model
