"""Reading and writing trajectories: CSV (with or without a header row), ``.npy`` and ``.npz``."""

from __future__ import annotations

import csv
import io as _io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._validation import check_array
from .arrays import MAX_CSV_BYTES, _one_line, read_npy, read_npz
from .files import atomic_open, check_input_file
from .safe import open_regular, shorten


def _read_csv(path: Path) -> tuple[np.ndarray, list[str]]:
    size = path.stat().st_size
    if size > MAX_CSV_BYTES:
        raise ValueError(
            f"{path}: {size:,} bytes of CSV; at most {MAX_CSV_BYTES:,} are read "
            "(store long trajectories as .npy)"
        )
    try:
        fd = open_regular(path, "trajectory file")  # a FIFO swapped in never blocks
        with os.fdopen(fd, newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not a UTF-8 text CSV file ({_one_line(exc)})") from None
    except csv.Error as exc:
        raise ValueError(f"{path} is not a readable CSV file ({_one_line(exc)})") from None
    if not rows:
        raise ValueError(f"{path} is empty: expected one row per state (after a header row)")
    if _all_numbers(rows[0]):  # no header: the first row is a state like the others
        header = [f"dim{i}" for i in range(len(rows[0]))]
        body, first = rows, 1
    else:
        header = [h.strip() for h in rows[0]]
        body, first = rows[1:], 2
    data = []
    for lineno, row in enumerate(body, start=first):
        if len(row) != len(header):
            raise ValueError(
                f"{path}, data row {lineno}: {len(row)} cells but the "
                f"{'header' if first == 2 else 'first row'} has {len(header)}"
            )
        vals = []
        for col, cell in enumerate(row):
            try:
                vals.append(float(cell))
            except ValueError:
                raise ValueError(
                    f"{path}, data row {lineno}, column {shorten(header[col])!r}: "
                    f"{shorten(cell)!r} is not a number (expected one numeric column per "
                    "dimension, under an optional header row)"
                ) from None
        data.append(vals)
    if not data:
        raise ValueError(f"{path} has a header but no data rows")
    return check_array(np.array(data), f"trajectory in {path}"), header


def _all_numbers(row: list[str]) -> bool:
    try:
        [float(cell) for cell in row]
    except ValueError:
        return False
    return True


def csv_has_header(path) -> bool:
    """Whether a trajectory CSV starts with a header row (its first row is not all numbers).

    :func:`read_trajectory` reads a CSV without one whole: every row is a state.
    """
    with open(path, newline="", encoding="utf-8") as fh:
        for row in csv.reader(fh):
            if row and not row[0].lstrip().startswith("#"):
                return not _all_numbers(row)
    return False


def read_trajectory(path, key: str | None = None) -> tuple[np.ndarray, list[str]]:
    """Read a trajectory file.

    Parameters
    ----------
    path : path-like
        ``.csv``: one row per state and one numeric column per dimension, under an optional
        header row (lines starting with ``#`` are comments). A first row that is all
        numbers is a state, not a header: a CSV without a header is read whole (every row
        a state, columns ``dim0``, ``dim1``, ...), never shortened by its first row;
        :func:`csv_has_header` tells which. ``.npy``: a 2-D array. ``.npz``: the array
        ``key`` (default ``"trajectory"``, or the only array in the file).
    key : str, optional
        Array name inside an .npz file.

    Returns
    -------
    trajectory : ndarray, shape (n_states, n_dims)
    columns : list of str
        Column names (``dim0``, ``dim1``, ... when the file has none).
    """
    path = check_input_file(path, "trajectory file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return _read_csv(path)
    if suffix not in (".npy", ".npz"):
        raise ValueError(f"{path}: unknown trajectory format {suffix!r}; use .csv, .npy or .npz")
    if suffix == ".npz":
        arrays = read_npz(path)
        names = list(arrays)
        name = key or ("trajectory" if "trajectory" in names else None)
        if name is None and len(names) == 1:
            name = names[0]
        if name not in names:
            raise ValueError(f"{path}: no array {key or 'trajectory'!r} inside; it holds {names}")
        arr = arrays[name]
    else:
        arr = read_npy(path)
    arr = check_array(arr, f"trajectory in {path}", ndim=(1, 2))
    arr = arr[:, None] if arr.ndim == 1 else arr
    return arr, [f"dim{i}" for i in range(arr.shape[1])]


def write_trajectory(
    path, trajectory, columns: Sequence[str] | None = None, unit: str = "rad"
) -> Path:
    """Write a trajectory (n_states, n_dims) atomically as .csv, .npy or .npz.

    CSV files get a header with the unit in every column name (``theta1_rad``, ...), unless
    ``columns`` are given. .npz files store the array as ``trajectory``.
    """
    path = Path(path)
    arr = check_array(trajectory, "trajectory", ndim=2)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        if columns is None:
            columns = [f"theta{i + 1}_{unit}" for i in range(arr.shape[1])]
        if len(columns) != arr.shape[1]:
            raise ValueError(f"{len(columns)} column names for {arr.shape[1]} columns")
        buf = _io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(columns)
        writer.writerows([[repr(float(v)) for v in row] for row in arr])
        with atomic_open(path, "w", encoding="utf-8") as fh:
            fh.write(buf.getvalue())
    elif suffix == ".npy":
        with atomic_open(path, "wb") as fh:
            np.save(fh, arr)
    elif suffix == ".npz":
        with atomic_open(path, "wb") as fh:
            np.savez(fh, trajectory=arr)
    else:
        raise ValueError(f"{path}: unknown trajectory format {suffix!r}; use .csv, .npy or .npz")
    return path
