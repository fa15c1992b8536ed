"""Reading ``.npy`` / ``.npz`` files with every header checked before anything is allocated."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import describe

#: Largest array data read from one file (bytes); a header claiming more is refused unread.
MAX_BYTES = 1 << 30
#: Largest CSV trajectory read (bytes of text; parsed into Python floats first).
MAX_CSV_BYTES = 256 << 20
#: Largest model metadata (bytes of JSON) and its deepest nesting.
MAX_META_BYTES = 16 << 20
MAX_META_DEPTH = 32
#: Most arrays in one .npz file.
MAX_MEMBERS = 4096


def _npy_header(fh, where: str) -> tuple[tuple[int, ...], np.dtype, int]:
    """(shape, dtype, header length) of the .npy stream ``fh``, nothing else read."""
    try:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ValueError(f"unsupported .npy format version {version}")
    except (ValueError, OSError, EOFError, SyntaxError, TypeError) as exc:
        raise ValueError(f"{where}: not a readable .npy array ({_one_line(exc)})") from None
    if dtype.hasobject or dtype.kind not in "biuf":
        raise ValueError(
            f"{where}: holds an array of dtype {dtype}; expected numbers (bool, int or float)"
        )
    return tuple(int(n) for n in shape), dtype, fh.tell()


def _check_claim(shape, dtype, available: int, where: str, total: int = 0) -> int:
    """The bytes ``shape`` x ``dtype`` claims; refuse a claim beyond the data or the limit."""
    need = math.prod(shape) * dtype.itemsize
    if need + total > MAX_BYTES:
        raise ValueError(
            f"{where}: claims an array of shape {shape} ({need:,} bytes); this vqtam reads at "
            f"most {MAX_BYTES:,} bytes of arrays from one file (vqtam.io.MAX_BYTES)"
        )
    if need != available:
        raise ValueError(
            f"{where}: the header claims shape {shape} of {dtype} ({need:,} bytes) but the "
            f"file holds {available:,} bytes of data (damaged or truncated)"
        )
    return need


def _one_line(exc: BaseException) -> str:
    from .safe import shorten

    return shorten(str(exc), 200) or type(exc).__name__


def read_npy(path, what: str = ".npy file") -> np.ndarray:
    """Read one .npy array after checking its header against the file and :data:`MAX_BYTES`."""
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        shape, dtype, head = _npy_header(fh, f"{path}")
        _check_claim(shape, dtype, size - head, f"{path}")
        fh.seek(0)
        try:
            return np.lib.format.read_array(fh, allow_pickle=False)
        except (ValueError, OSError, EOFError) as exc:
            raise ValueError(f"{path} is not a readable {what} ({_one_line(exc)})") from None


def read_npz(path, what: str = ".npz file") -> dict[str, np.ndarray]:
    """Every array of an .npz archive, each header checked before it is read.

    Keys are the member names without ``.npy``. Refuses, naming the file: not a zip archive,
    more than :data:`MAX_MEMBERS` members, a member that is not a numeric .npy array, a header
    whose shape claims more (or less) data than the member holds, more than :data:`MAX_BYTES`
    in all.
    """
    path = Path(path)
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise ValueError(
            f"{path} is not a readable {what} (not a zip archive, damaged or truncated: "
            f"{_one_line(exc)})"
        ) from None
    out: dict[str, np.ndarray] = {}
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_MEMBERS:
            raise ValueError(f"{path}: {len(infos)} arrays inside; at most {MAX_MEMBERS} read")
        total = 0
        for info in infos:
            name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
            where = f"{path}, array {name!r}"
            if info.file_size > MAX_BYTES:
                raise ValueError(
                    f"{where}: {info.file_size:,} bytes; at most {MAX_BYTES:,} are read"
                )
            try:
                with zf.open(info) as fh:
                    shape, dtype, head = _npy_header(fh, where)
                    total += _check_claim(shape, dtype, info.file_size - head, where, total)
                with zf.open(info) as fh:
                    out[name] = np.lib.format.read_array(fh, allow_pickle=False)
            except (
                zipfile.BadZipFile,
                OSError,
                EOFError,
                RuntimeError,
                NotImplementedError,
            ) as exc:
                raise ValueError(f"{where}: damaged or truncated ({_one_line(exc)})") from None
            except ValueError as exc:
                if str(exc).startswith(str(path)):
                    raise
                raise ValueError(f"{where}: not readable ({_one_line(exc)})") from None
    return out


def _depth(value: Any) -> int:
    """Nesting depth of JSON data, iteratively (no recursion limit)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > MAX_META_DEPTH:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def parse_metadata(blob: np.ndarray, path) -> dict:
    """The JSON object stored as uint8 bytes in a file; refused unless an object of bounded
    size and depth."""
    if blob.ndim != 1 or blob.dtype != np.uint8:
        raise ValueError(
            f"{path} is damaged: its metadata is {describe(blob)}, expected 1-D bytes"
        )
    if blob.size > MAX_META_BYTES:
        raise ValueError(f"{path}: metadata of {blob.size:,} bytes; at most {MAX_META_BYTES:,}")
    text = blob.tobytes()
    opening = sum(text.count(c) for c in (b"[", b"{"))
    try:
        if opening > 10 * MAX_META_DEPTH and _raw_depth(text) > MAX_META_DEPTH:
            raise RecursionError
        meta = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(
            f"{path} is damaged: its metadata is not valid JSON ({_one_line(exc)})"
        ) from None
    except RecursionError:
        meta = None
        depth = MAX_META_DEPTH + 1
    else:
        depth = _depth(meta)
    if depth > MAX_META_DEPTH:
        raise ValueError(
            f"{path} is damaged: its metadata is nested deeper than {MAX_META_DEPTH} levels"
        )
    if not isinstance(meta, dict):
        raise ValueError(
            f"{path} is damaged: its metadata is a JSON {_json_type(meta)}, expected an object"
        )
    return meta


def _raw_depth(text: bytes) -> int:
    """Bracket depth of JSON text (strings skipped), without parsing it."""
    depth = deepest = 0
    in_str = escape = False
    for byte in text:
        if in_str:
            if escape:
                escape = False
            elif byte == 0x5C:
                escape = True
            elif byte == 0x22:
                in_str = False
        elif byte == 0x22:
            in_str = True
        elif byte in (0x5B, 0x7B):
            depth += 1
            deepest = max(deepest, depth)
        elif byte in (0x5D, 0x7D):
            depth -= 1
    return deepest


def _json_type(value: Any) -> str:
    for t, name in ((bool, "boolean"), (dict, "object"), (list, "array"), (str, "string")):
        if isinstance(value, t):
            return name
    return "null" if value is None else "number"
