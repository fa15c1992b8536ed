"""Writing a report folder atomically: swap, manifest, recovery of a crashed swap."""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import json
import math
import os
import re
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..io import current_umask, pid_alive
from ..io.safe import member_path, shorten
from .content import Figure, Section, Table, _check_name
from .render import _jsonable, _render

#: File that marks a folder as a report written by :func:`write_report` (safe to replace).
MARKER = ".vqtam-report"


# ------------------------------------------------------------------------------ writing
def _umask() -> int:
    return current_umask()


#: The files of a report written before manifests were recorded (and of a partial one).
_LAYOUT = ("report.html", "report.md", "numbers.json", MARKER)
_LAYOUT_DIRS = {"figures": ".png", "tables": ".csv"}
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _missing(value: Any) -> bool:
    """Whether a table cell holds no measurement (a float NaN)."""
    return isinstance(value, float) and math.isnan(value)


def _exchange(a: Path, b: Path) -> bool:
    """Swap the folders ``a`` and ``b`` atomically; False where the system cannot."""
    import ctypes
    import errno

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EXDEV):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _manifest(folder: Path) -> set[str] | None:
    """The relative paths a report folder lists as its own (None: no readable manifest).

    The manifest is a file in the folder, so it is not trusted: only the entries that name a
    file inside the folder count (:func:`vqtam.io.safe.member_path`: no ``..``, no absolute
    path, no symbolic link on the way); the others are ignored, never deleted."""
    try:
        data = json.loads((folder / MARKER).read_text(encoding="utf-8"))
        files = data["files"]
    except (OSError, ValueError, TypeError, KeyError):
        return None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return {f for f in files if member_path(folder, f) is not None}


def _own_files(folder: Path) -> set[str]:
    """Files of ``folder`` that a report wrote: its manifest, or the fixed layout."""
    listed = _manifest(folder)
    if listed is not None:
        return listed | {MARKER}
    own = set(_LAYOUT)
    for sub, suffix in _LAYOUT_DIRS.items():
        with contextlib.suppress(OSError):
            own |= {f"{sub}/{p.name}" for p in (folder / sub).iterdir() if p.suffix == suffix}
    return own


def _retire(folder: Path, out: Path) -> list[str]:
    """Delete a replaced (or left-over) report folder, file by listed file.

    Files the report did not write are never deleted: they are moved into ``out`` (when it
    exists and the name is free) or the folder is kept as ``out.kept-STAMP``. Returns the
    relative paths of the foreign files, for a warning.
    """
    own = _own_files(folder)
    for rel in sorted(own, key=lambda r: r.count("/"), reverse=True):
        p = member_path(folder, rel)
        with contextlib.suppress(OSError):
            if p is not None and p.is_file() and not p.is_symlink():
                p.unlink()
    for sub in _LAYOUT_DIRS:
        with contextlib.suppress(OSError):
            if not (folder / sub).is_symlink():
                (folder / sub).rmdir()  # only when empty
    foreign = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if not p.is_dir())
    foreign += sorted(  # empty folders someone made
        str(p.relative_to(folder)) for p in folder.iterdir() if p.is_dir() and not any(p.iterdir())
    )
    if not foreign:
        with contextlib.suppress(OSError):
            folder.rmdir()
        return []
    if out.is_dir():
        for entry in list(folder.iterdir()):
            target = out / entry.name
            if not target.exists() and not target.is_symlink():
                with contextlib.suppress(OSError):
                    os.replace(entry, target)
    with contextlib.suppress(OSError):
        folder.rmdir()
    if folder.exists():
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S")
        kept = out.with_name(f"{out.name}.kept-{stamp}-{os.getpid()}")
        with contextlib.suppress(OSError):
            os.replace(folder, kept)
    return foreign


def recover(out_dir) -> list[str]:
    """Repair what a killed run left next to ``out_dir``; return the foreign files kept.

    A report moved aside (``.DIR.old-PID-*``) by a run that died before the new one took its
    place is moved back when DIR is missing; every other left-over folder of a dead run
    (``.DIR.tmp-PID-*``, ``.DIR.old-PID-*``) is retired file by listed file (:func:`_retire`).
    Folders of runs still alive are left alone.
    """
    out = Path(out_dir).expanduser()
    parent = out.absolute().parent
    if not parent.is_dir():
        return []
    kept: list[str] = []
    pattern = re.compile(rf"^\.{re.escape(out.name)}\.(tmp|old)-(\d+)-")
    leftovers = []
    for p in parent.iterdir():
        m = pattern.match(p.name)
        if m and p.is_dir() and not p.is_symlink() and not pid_alive(int(m.group(2))):
            leftovers.append((m.group(1), p))
    for kind, p in sorted(leftovers, key=lambda kp: kp[0] != "old"):
        if kind == "old" and not out.exists() and (p / MARKER).is_file():
            os.replace(p, out)  # the gap of a two-rename swap: the old report comes back
            continue
        kept += _retire(p, out)
    return kept


def check_out_dir(out_dir) -> Path:
    """Check, before any long work, that a report can be written to ``out_dir``.

    Returns the path. Raises OSError (or ValueError) with a message that names the folder if
    it is a file, is a folder that is not a report written here, or its parent cannot be
    written.
    """
    out = Path(out_dir).expanduser()
    if out.is_symlink():
        raise ValueError(
            f"report folder {out} is a symbolic link (to {shorten(os.readlink(out))}); refusing "
            "to replace it: give the folder itself"
        )
    with contextlib.suppress(OSError):
        recover(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"report folder {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).exists():
        raise ValueError(
            f"report folder {out}: exists, is not empty and holds no report written by "
            f"vqtam (no {MARKER} file); refusing to replace it: choose another folder"
        )
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=parent)
    except OSError as exc:
        raise OSError(
            f"report folder {out}: cannot write in {parent} ({exc.strerror or exc})"
        ) from None
    os.rmdir(probe)
    return out


def _swap(tmp: Path, out: Path, parent: Path) -> Path | None:
    """Put ``tmp`` at ``out``; return where the replaced report now is (None: there was none).

    The exchange leaves no moment without ``out``. The fallback moves the old report aside
    under a name :func:`recover` knows, so a crash between its two renames is repaired.
    """
    if not out.exists():
        os.replace(tmp, out)  # an empty folder made meanwhile is replaced; a full one refuses
        return None
    if _exchange(tmp, out):
        return tmp  # the old report, at the temporary name, with its manifest
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=parent))
    os.rmdir(old)
    os.replace(out, old)
    try:
        os.replace(tmp, out)
    except BaseException:
        os.replace(old, out)
        raise
    return old


def write_report(
    out_dir,
    title: str,
    sections: Sequence[Section],
    *,
    subtitle: str | None = None,
    numbers: Mapping[str, Any] | None = None,
) -> Path:
    """Write a complete report folder atomically (see the module docstring).

    Parameters
    ----------
    out_dir : path-like
        The report folder. Created, or replaced if it holds a previous report.
    title : str
    sections : sequence of Section
    subtitle : str, optional
        A line under the title (defaults to the time of writing, UTC).
    numbers : mapping, optional
        Extra machine-readable results stored in numbers.json under ``"numbers"`` (numpy
        scalars and arrays are converted; NaN and inf become null).

    Returns
    -------
    pathlib.Path
        ``out_dir``.
    """
    out = check_out_dir(out_dir)
    if subtitle is None:
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
        subtitle = f"Written by vqtam on {stamp}."
    figures: dict[str, Figure] = {}
    tables: dict[str, Table] = {}
    for sec in sections:
        for item in sec.items:
            if isinstance(item, Figure):
                _check_name(item.name, "figure")
                if item.name in figures:
                    raise ValueError(f"two figures are named {item.name!r}")
                figures[item.name] = item
            elif isinstance(item, Table):
                _check_name(item.name, "table")
                if item.name in tables:
                    raise ValueError(f"two tables are named {item.name!r}")
                tables[item.name] = item
    parent = out.absolute().parent
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=parent))
    written: list[str] = []
    try:
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; a report is not
        (tmp / "figures").mkdir()
        (tmp / "tables").mkdir()
        pngs = {}
        for name, fig in figures.items():
            pngs[name] = fig.png()
            (tmp / "figures" / f"{name}.png").write_bytes(pngs[name])
            written.append(f"figures/{name}.png")
        payload: dict[str, Any] = {"title": title, "tables": {}}
        for name, table in tables.items():
            cols, rows = table.normalised()
            with open(tmp / "tables" / f"{name}.csv", "w", newline="", encoding="utf-8") as fh:
                writer = csv.writer(fh)
                writer.writerow(cols)
                # a value that was not measured (NaN) is an empty cell, as in numbers.json's
                # null, never the word "nan"
                writer.writerows([["" if _missing(v) else v for v in r] for r in rows])
            written.append(f"tables/{name}.csv")
            payload["tables"][name] = [dict(zip(cols, r, strict=True)) for r in rows]
        if numbers is not None:
            payload["numbers"] = numbers
        (tmp / "numbers.json").write_text(
            json.dumps(_jsonable(payload), indent=2, allow_nan=False) + "\n", encoding="utf-8"
        )
        page, md = _render(title, subtitle, sections, pngs)
        (tmp / "report.html").write_text(page, encoding="utf-8")
        (tmp / "report.md").write_text(md, encoding="utf-8")
        written += ["numbers.json", "report.html", "report.md"]
        manifest = {"written_by": "vqtam.report.write_report", "files": sorted(written)}
        (tmp / MARKER).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
        old = _swap(tmp, out, parent)
    except BaseException:
        if tmp.exists():
            _retire(tmp, out)
        raise
    foreign = _retire(old, out) if old is not None else []
    if foreign:
        import warnings

        shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
        warnings.warn(
            f"{out}: kept {len(foreign)} file(s) that the report did not write ({shown})",
            stacklevel=2,
        )
    return out
