"""Reproduction logs as files: CSV (``#`` comment lines, then a table) and NPZ (never pickle).

``.csv``: ``#`` comment lines with the format, the units and the stop (JSON values), then a
header row and one row per step::

    step, timestamp_s, step_time_s, model_time_s, supervisor_time_s, plant_time_s,
    setpoint1_rad .. setpointN_rad, measured1_rad .. measuredN_rad, ee_x_m, ee_y_m, ee_z_m

(``setpointJ_m``, ``measuredJ_m`` for a prismatic joint J: metres, the meta's ``joint_units``.)

``.npz``: one array per field plus a JSON metadata entry. Both are written atomically
(:func:`vqtam.io.atomic_open`); :func:`read_log` checks every field it reads (whole numbers in
range, strings, shapes) and names the first one that is wrong.
"""

from __future__ import annotations

import csv
import io as _io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..._validation import available_memory
from ...io import MAX_CSV_BYTES, atomic_open, check_input_file, parse_metadata, read_npz
from ...io.checks import check_whole, damaged
from ...io.safe import open_regular, shorten
from .log import FORMAT, ReproductionLog

__all__ = ["LOG_FORMAT", "LOG_FORMAT_VERSION", "MAX_JOINTS", "read_log", "write_log"]

LOG_FORMAT = "vqtam-reproduction-log"
LOG_FORMAT_VERSION = 1
_META_KEY = "__vqtam_log_meta__"
_SCALAR_COLUMNS = (
    ("timestamps", "timestamp_s"),
    ("step_time", "step_time_s"),
    ("model_time", "model_time_s"),
    ("supervisor_time", "supervisor_time_s"),
    ("plant_time", "plant_time_s"),
)
_VECTOR_FIELDS = ("initial_history", "held_setpoint", "rejected_setpoint", "rejected_measurement")
#: Most joints a log may declare (checked before its columns are built).
MAX_JOINTS = 64


def _columns(n_joints: int, meta: dict[str, Any] | None = None) -> list[str]:
    """The CSV header; a joint's unit is ``rad``, or ``m`` where the log's meta
    ``joint_units`` says so (a prismatic joint)."""
    units = _joint_units(n_joints, meta)
    cols = ["step"] + [c for _, c in _SCALAR_COLUMNS]
    cols += [f"setpoint{j + 1}_{u}" for j, u in enumerate(units)]
    cols += [f"measured{j + 1}_{u}" for j, u in enumerate(units)]
    return [*cols, "ee_x_m", "ee_y_m", "ee_z_m"]


def _joint_units(n_joints: int, meta: dict[str, Any] | None) -> list[str]:
    """Per joint ``"rad"`` or ``"m"``: the run's ``joint_units`` (written only for an arm with
    a prismatic joint), else all ``"rad"``."""
    units = (meta or {}).get("joint_units")
    if isinstance(units, list) and len(units) == n_joints and set(units) <= {"rad", "m"}:
        return [str(u) for u in units]
    return ["rad"] * n_joints


def _to_json(a: np.ndarray) -> Any:
    """Nested lists with None for NaN (JSON has no NaN)."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return None if not math.isfinite(a) else float(a)
    return [_to_json(x) for x in a]


def _from_json(v: Any) -> np.ndarray:
    if v is None:
        return np.array(np.nan)
    if isinstance(v, list):
        return np.array([_from_json(x) for x in v], dtype=float)
    return np.array(float(v))


def _header(meta: dict[str, Any]) -> str:
    lines = [f"# {LOG_FORMAT} version {LOG_FORMAT_VERSION}"]
    lines.append(
        "# units: angles rad, positions m, times s (wall clock, plant clock for timestamp_s)"
    )
    for key, value in meta.items():
        lines.append(f"# {key}: {json.dumps(value, sort_keys=True)}")
    return "\n".join(lines) + "\n"


def _log_meta(log: ReproductionLog) -> dict[str, Any]:
    meta = {
        "stop_reason": log.stop_reason,
        "stop_message": log.stop_message,
        "stop_step": int(log.stop_step),
        "n_joints": int(log.n_joints),
    }
    for name in _VECTOR_FIELDS:
        meta[name] = _to_json(getattr(log, name))
    meta["meta"] = log.meta
    return meta


def _row(k: int, values: list[float]) -> list[str]:
    return [str(k), *(repr(float(v)) for v in values)]


def _step_values(log: ReproductionLog, k: int) -> list[float]:
    out = [float(getattr(log, name)[k]) for name, _ in _SCALAR_COLUMNS]
    return out + list(log.setpoints[k]) + list(log.measured[k]) + list(log.ee_positions[k])


def write_log(log: ReproductionLog, path) -> Path:
    """Write ``log`` atomically to ``path`` (.csv or .npz). Returns the path."""
    path = Path(path)
    suffix = path.suffix.lower()
    meta = _log_meta(log)
    if suffix == ".csv":
        buf = _io.StringIO()
        buf.write(_header(meta))
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(_columns(log.n_joints, log.meta))
        for k in range(log.n_steps):
            writer.writerow(_row(k, _step_values(log, k)))
        with atomic_open(path, "w", encoding="utf-8") as fh:
            fh.write(buf.getvalue())
    elif suffix == ".npz":
        full = {"format": LOG_FORMAT, "format_version": LOG_FORMAT_VERSION, **meta}
        blob = np.frombuffer(json.dumps(full, sort_keys=True).encode("utf-8"), dtype=np.uint8)
        arrays = {
            name: np.asarray(getattr(log, name), dtype=float)
            for name in ReproductionLog.STEP_ARRAYS
        }
        with atomic_open(path, "wb") as fh:
            np.savez(fh, **{_META_KEY: blob}, **arrays)
    else:
        raise ValueError(f"{path}: unknown log format {suffix!r}; use .csv or .npz")
    return path


def _whole(meta: dict[str, Any], key: str, lo: int, hi: int, path: Path) -> int:
    return check_whole(meta.get(key), key, path, lo, hi)


def _text(meta: dict[str, Any], key: str, path: Path) -> str:
    v = meta.get(key)
    if not isinstance(v, str):
        raise damaged(path, key, "a string", v)
    return v


def _n_joints(meta: dict[str, Any], path: Path) -> int:
    return _whole(meta, "n_joints", 1, MAX_JOINTS, path)


def _build(meta: dict[str, Any], arrays: dict[str, np.ndarray], path: Path) -> ReproductionLog:
    nj = _n_joints(meta, path)
    info = meta.get("meta", {})
    if info is None:
        info = {}
    if not isinstance(info, dict):
        raise damaged(path, "meta", "a JSON object", info)
    try:
        n = len(arrays["setpoints"])
        kw = {name: np.asarray(arrays[name], dtype=float) for name in ReproductionLog.STEP_ARRAYS}
        kw["setpoints"] = kw["setpoints"].reshape(n, nj)
        kw["measured"] = kw["measured"].reshape(n, nj)
        kw["ee_positions"] = kw["ee_positions"].reshape(n, 3)
        for name, _ in _SCALAR_COLUMNS:
            kw[name] = kw[name].reshape(n)
        for name in _VECTOR_FIELDS:
            kw[name] = _from_json(meta[name]).reshape(-1, nj)
        for name in _VECTOR_FIELDS[1:]:
            kw[name] = kw[name].reshape(nj)
    except (KeyError, TypeError, ValueError, AttributeError, RecursionError, OverflowError) as exc:
        raise ValueError(f"{path} is not a complete vqtam reproduction log ({exc!r})") from None
    # a journal says -1 (the run had not stopped); a finished log, the rows it holds
    return ReproductionLog(
        stop_reason=_text(meta, "stop_reason", path),
        stop_message=_text(meta, "stop_message", path),
        stop_step=_whole(meta, "stop_step", -1, n, path),
        meta=dict(info),
        **kw,
    )


def _comment(line: str, meta: dict[str, Any], path: Path) -> None:
    """Store the JSON value of a ``# key: value`` comment line in ``meta``."""
    key, sep, value = line[1:].partition(":")
    if sep and key.strip() != "units":
        try:
            meta[key.strip()] = parse_metadata(
                np.frombuffer(f'{{"v": {value}}}'.encode(), np.uint8), path
            )["v"]
        except ValueError as exc:
            raise ValueError(
                f"{path}: damaged comment line {shorten(line.strip())!r} ({shorten(str(exc))})"
            ) from None


def _table(fh, path: Path, n_cols: int) -> np.ndarray:
    """The data rows after the header row, parsed straight into float64 by numpy's C reader.

    Memory: the array (8 bytes per value, about 0.4x the text) plus numpy's read chunk; no
    Python object per cell (the earlier list-of-lists reading took about 43x the file size).
    """
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
            table = np.loadtxt(fh, delimiter=",", dtype=float, ndmin=2, comments=None)
    except ValueError as exc:
        raise ValueError(
            f"{path}: a data row is not numeric or has the wrong length ({shorten(str(exc))})"
        ) from None
    if table.size == 0:
        return np.empty((0, n_cols))
    if table.shape[1] != n_cols:
        raise ValueError(
            f"{path}: a data row is not numeric or has the wrong length ({table.shape[1]} "
            f"values per row, expected {n_cols})"
        )
    return table


def _read_csv_log(path: Path) -> ReproductionLog:
    meta: dict[str, Any] = {}
    size = path.stat().st_size
    if size > MAX_CSV_BYTES:
        raise ValueError(f"{path}: {size:,} bytes of CSV log; at most {MAX_CSV_BYTES:,} read")
    need, avail = 1.0 * size + (16 << 20), available_memory()
    if need > 0.8 * avail:
        raise ValueError(
            f"{path}: reading {size:,} bytes of CSV log needs about {need / 1e6:.0f} MB; about "
            f"{avail / 1e6:.0f} MB is available"
        )
    with os.fdopen(open_regular(path, "log file"), newline="", encoding="utf-8") as fh:
        first = fh.readline(4096)
        if not first.startswith(f"# {LOG_FORMAT}"):
            raise ValueError(
                f"{path} is not a vqtam reproduction log (first line {shorten(first, 60)!r})"
            )
        version = first.split("version")[-1].strip()
        if version != str(LOG_FORMAT_VERSION):
            raise ValueError(
                f"{path} has log format version {shorten(version, 20)}; this vqtam reads "
                f"version {LOG_FORMAT_VERSION}"
            )
        header = None
        for line in iter(fh.readline, ""):
            if line.startswith("#"):
                _comment(line, meta, path)
            elif line.strip():
                header = next(csv.reader([line]))
                break
        if header is None:
            raise ValueError(f"{path} has no header row")
        nj = _n_joints(meta, path)
        inner = meta.get("meta") if isinstance(meta.get("meta"), dict) else None
        expected = _columns(nj, inner)
        if len(header) != len(_columns(0)) + 2 * nj or header != expected:
            raise ValueError(
                f"{path}: unexpected columns {shorten(header[:8])}...; expected {expected[:8]}..."
            )
        table = _table(fh, path, len(header))
    arrays: dict[str, np.ndarray] = {}
    for i, (name, _) in enumerate(_SCALAR_COLUMNS, start=1):
        arrays[name] = table[:, i]
    c = 1 + len(_SCALAR_COLUMNS)
    arrays["setpoints"] = table[:, c : c + nj]
    arrays["measured"] = table[:, c + nj : c + 2 * nj]
    arrays["ee_positions"] = table[:, c + 2 * nj : c + 2 * nj + 3]
    return _build(meta, arrays, path)


def read_log(path) -> ReproductionLog:
    """Read a reproduction log (.csv or .npz) or a journal (``*.journal.csv``).

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not a vqtam log, damaged, or an unknown format version; the message says which.
    """
    path = check_input_file(path, "log file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        try:
            return _read_csv_log(path)
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path} is not a text CSV log ({exc})") from None
    if suffix != ".npz":
        raise ValueError(f"{path}: unknown log format {suffix!r}; use .csv or .npz")
    arrays = read_npz(path, what="reproduction log")
    if _META_KEY not in arrays:
        raise ValueError(f"{path} is not a vqtam reproduction log (no log metadata)")
    meta = parse_metadata(arrays.pop(_META_KEY), path)
    if meta.get("format") != LOG_FORMAT:
        raise ValueError(f"{path} is not a vqtam reproduction log (format {meta.get('format')!r})")
    if meta.get("format_version") != LOG_FORMAT_VERSION:
        raise ValueError(
            f"{path} has log format version {meta.get('format_version')!r}; this "
            f"vqtam reads version {LOG_FORMAT_VERSION}"
        )
    return _build(meta, arrays, path)


# the record's save and load (ReproductionLog.save / .load) go through these two
FORMAT.update(read=read_log, write=write_log)
