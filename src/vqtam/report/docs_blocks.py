"""Numbers are derived, never typed: generated blocks of the docs, one registry of families.

Every measured number in the README and ``docs/*.md`` sits between two markers::

    <!-- vqtam:begin lfd:headline -->
    ... generated from docs/lfd_numbers.json, never typed ...
    <!-- vqtam:end lfd:headline -->

A block's name says its *family* (the part before the first ``:`` when it names a family of
:data:`FAMILIES`; otherwise the study's, whose blocks keep their old names: ``claims``,
``claim:C8``, ...). Each family has one committed numbers file (JSON), written by the command
that measures it, and one renderer module with ``render(name, numbers) -> str`` and
``BLOCK_NAMES`` (the names it renders; ``"prefix:*"`` for a parametrised one). The command
writes the file and rewrites its family's blocks (:func:`update_family`); ``tests/
test_docs_numbers.py`` fails when any block differs from what its committed file renders
(:func:`check_docs`). Families whose numbers hold timings record the machine, the date and
the load beside them (:func:`machine_record`); those are rendered, never compared with a run.

The registry of families and the rendering of a block are :mod:`vqtam.report.docs_families`
(re-exported here); this module reads and rewrites the files: the markers, the numbers files,
the check, and ``python -m vqtam.report.docs_blocks``. The renderer modules are named by string
and imported only when a block of theirs is met, so neither module depends on any of them.
"""

from __future__ import annotations

import json
import os
import platform
import re
import tempfile
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

from .docs_families import (
    FAMILIES,
    Family,
    block_names,
    family_of,
    is_known_block,
    machine_text,
    render,
    render_entry,
)

__all__ = [
    "FAMILIES",
    "Family",
    "block_names",
    "check_docs",
    "check_markers",
    "committed_numbers",
    "doc_files",
    "family_of",
    "load_numbers",
    "machine_record",
    "machine_text",
    "main",
    "render",
    "render_entry",
    "update_docs",
    "update_family",
    "update_text",
    "write_numbers",
]


_BLOCK = re.compile(
    r"(<!-- vqtam:begin (?P<name>[\w:.-]+) -->\n)(?P<body>.*?)(<!-- vqtam:end (?P=name) -->)",
    re.S,
)
_ANY_MARK = re.compile(r"<!-- vqtam:(begin|end) ([\w:.-]+) -->")


# ---------------------------------------------------------------------------- numbers files
def load_numbers(path) -> dict:
    """A numbers file (:func:`write_numbers`)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def write_numbers(path, numbers: dict) -> Path:
    """Write a numbers file atomically (sorted keys, one stable text per content)."""
    path = Path(path)
    _atomic_write(path, json.dumps(numbers, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    return path


def machine_record() -> dict:
    """Where and when timings were taken: host, CPUs, load average, date (UTC), Python."""
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover - not on Linux/macOS
        load = None
    return {
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": load,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "python": platform.python_version(),
    }


# ---------------------------------------------------------------------------- files
def doc_files(root) -> list[Path]:
    """README.md and docs/*.md under ``root``."""
    root = Path(root)
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))] if p.exists()]


def _balanced(text: str, where: str) -> None:
    n_marks, n_blocks = len(_ANY_MARK.findall(text)), len(_BLOCK.findall(text))
    if n_marks != 2 * n_blocks:
        raise ValueError(
            f"{where}markers must come in begin/end pairs of one name, got {n_marks} markers "
            f"for {n_blocks} blocks"
        )


def update_text(text: str, numbers: Mapping[str, dict]) -> str:
    """``text`` with the body of every block of a family in ``numbers`` (family -> numbers)
    replaced by its rendering; other families' blocks are kept; unbalanced marks raise."""
    _balanced(text, "")

    def sub(m: re.Match) -> str:
        family = family_of(m.group("name"))
        if family not in numbers:
            return m.group(0)
        return m.group(1) + render(m.group("name"), numbers[family]) + m.group(4)

    return _BLOCK.sub(sub, text)


def check_markers(root, families: Iterable[str] | None = None) -> None:
    """Raise ``ValueError`` naming the file when markers are unbalanced or a block unknown."""
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        _balanced(text, f"{path.name}: ")
        for name in (m[1] for m in _BLOCK.findall(text)):
            if families is not None and family_of(name) not in families:
                continue
            if not is_known_block(name):
                raise ValueError(
                    f"{path.name}: block must be one of {sorted(block_names(family_of(name)))}"
                    f" (family {family_of(name)}), got {name!r}"
                )


def committed_numbers(root, families: Iterable[str] | None = None) -> dict[str, dict]:
    """Family -> its committed numbers under ``root`` (families whose file exists)."""
    out = {}
    for name in families if families is not None else FAMILIES:
        path = Path(root) / FAMILIES[name].numbers
        if path.exists():
            out[name] = load_numbers(path)
    return out


def check_docs(root, numbers: Mapping[str, dict] | None = None) -> list[str]:
    """Every block that differs from what its family's numbers render: ``"file: block"``.

    ``numbers`` (family -> numbers) checks those families' blocks only; by default every
    block is checked against the committed files, and one whose family has no file is reported
    as ``"file: block (no FILE)"``.
    """
    every = numbers is None
    numbers = committed_numbers(root) if every else numbers
    out = []
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        for m in _BLOCK.finditer(text):
            name, family = m.group("name"), family_of(m.group("name"))
            if family not in numbers:
                if every:
                    out.append(f"{path.name}: {name} (no {FAMILIES[family].numbers})")
            elif m.group("body") != render(name, numbers[family]):
                out.append(f"{path.name}: {name}")
        if len(_ANY_MARK.findall(text)) != 2 * len(_BLOCK.findall(text)):
            out.append(f"{path.name}: unbalanced markers")
    return out


def update_docs(root, numbers: Mapping[str, dict]) -> list[Path]:
    """Rewrite the blocks of the families in ``numbers`` under ``root``; the files changed.

    Every file is rendered before any is written, so a bad block changes no file.
    """
    check_markers(root, numbers)
    new = {}
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        rendered = update_text(text, numbers)
        if rendered != text:
            new[path] = rendered
    for path, text in new.items():
        _atomic_write(path, text)
    return list(new)


def update_family(root, family: str, numbers: dict) -> list[Path]:
    """Write family ``family``'s numbers file under ``root`` and rewrite its blocks.

    The blocks are rendered (and checked) first: numbers that cannot render change nothing.
    Returns the files changed, the numbers file first.
    """
    root = Path(root)
    check_markers(root, [family])
    for path in doc_files(root):  # render every block before writing anything
        update_text(path.read_text(encoding="utf-8"), {family: numbers})
    target = write_numbers(root / FAMILIES[family].numbers, numbers)
    return [target, *update_docs(root, {family: numbers})]


def _atomic_write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv=None) -> int:
    """``python -m vqtam.report.docs_blocks [ROOT] [--check | --render | --commands FAMILY]``.

    ``--check`` lists the blocks that differ from their committed numbers (exit 1 if any);
    ``--render`` rewrites every block from the committed numbers (after a renderer changed);
    ``--commands FAMILY`` prints the family's measuring commands, one a line (``./run docs``).
    """
    import argparse

    parser = argparse.ArgumentParser(prog="python -m vqtam.report.docs_blocks")
    parser.add_argument("root", nargs="?", default=".")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--check", action="store_true")
    what.add_argument("--render", action="store_true")
    what.add_argument("--commands", metavar="FAMILY", choices=sorted(FAMILIES))
    args = parser.parse_args(argv)
    if args.commands:
        print("\n".join(FAMILIES[args.commands].commands))
        return 0
    if args.render:
        for path in update_docs(args.root, committed_numbers(args.root)):
            print(f"rewrote {path}")
        return 0
    bad = check_docs(args.root)
    print("\n".join(bad) if bad else "every block is what its numbers render")
    return 1 if bad else 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
