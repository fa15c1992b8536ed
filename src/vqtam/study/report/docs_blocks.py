"""The docs quote the run: blocks between markers, rewritten from the study's numbers.

Every study number in the README and ``docs/*.md`` sits between two markers::

    <!-- vqtam:begin claims -->
    ... generated, never typed ...
    <!-- vqtam:end claims -->

and is rendered by :func:`render` from a *docs numbers* file (:func:`doc_numbers`: the
claims of one full study run with their verdicts, stabilities and texts; no wall times, so
the same commit gives the same file). ``vqtam paper --update-docs`` runs the full study,
writes ``docs/study_numbers.json`` and rewrites every block (:func:`update_docs`);
``tests/test_study_docs.py`` fails when a block differs from what the committed file
renders, or (``slow``) when the file differs from a fresh run at the same commit.

Blocks (:data:`BLOCKS`): ``claims`` (the README's headline table), ``study-headline``
(docs/study.md's, with the paper's words), ``claim:ID`` (one claim's measured figures,
verdict, stability and details as a paragraph), ``stability`` (every verdict's stability).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "BLOCKS",
    "DOCS_NUMBERS",
    "UPDATE_COMMAND",
    "check_docs",
    "check_markers",
    "doc_files",
    "doc_numbers",
    "load_numbers",
    "numbers_of_run",
    "render",
    "update_docs",
    "update_text",
    "write_numbers",
]

#: Where the numbers the docs quote are committed, relative to the repository root.
DOCS_NUMBERS = Path("docs") / "study_numbers.json"
#: The command that writes them (recorded in the file).
UPDATE_COMMAND = "vqtam paper --update-docs"

_BLOCK = re.compile(
    r"(<!-- vqtam:begin (?P<name>[\w:.-]+) -->\n)(?P<body>.*?)(<!-- vqtam:end (?P=name) -->)",
    re.S,
)
_ANY_MARK = re.compile(r"<!-- vqtam:(begin|end) ([\w:.-]+) -->")


def _claim_fields(c: Any, stability: dict | None) -> dict[str, Any]:
    get = c.get if isinstance(c, dict) else lambda k, d="": getattr(c, k, d)
    return {
        "id": get("id"),
        "statement": get("statement"),
        "verdict": get("verdict"),
        "reading": get("reading", ""),
        "measured": get("measured"),
        "details": get("details", ""),
        "protocol": get("protocol", ""),
        "stability": stability or get("stability", None) or {},
    }


def doc_numbers(claims: list, stabilities: dict | None, result: Any, command: str) -> dict:
    """The docs' numbers of one study run (JSON-compatible, no wall times).

    Parameters
    ----------
    claims : list of Claim (or their numbers.json dicts)
    stabilities : dict of id -> dict, optional
        :meth:`Stability.as_dict` per claim.
    result : StudyResult or None
        For its settings (seeds, base seed).
    command : str
        The command that produced the numbers.
    """
    st = stabilities or {}
    s = getattr(result, "settings", None)
    return {
        "command": command,
        "n_seeds": getattr(s, "n_seeds", None),
        "base_seed": getattr(s, "base_seed", None),
        "claims": [_claim_fields(c, _as_dict(st.get(_id(c)))) for c in claims],
    }


def numbers_of_run(result: Any, command: str = UPDATE_COMMAND) -> dict:
    """The docs' numbers of a study result: its claims, their stabilities (as the report)."""
    from ..claims import evaluate_claims
    from ..claims.stability import bootstrap_verdicts

    claims = evaluate_claims(result)
    st = bootstrap_verdicts(result, claims, int(getattr(result.settings, "n_resamples", 0)))
    return doc_numbers(claims, {k: v.as_dict() for k, v in st.items()}, result, command)


def _id(c: Any) -> str:
    return c["id"] if isinstance(c, dict) else c.id


def _as_dict(st: Any) -> dict | None:
    if st is None:
        return None
    return st.as_dict() if hasattr(st, "as_dict") else dict(st)


def load_numbers(path) -> dict:
    """A docs numbers file (:func:`write_numbers`)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def write_numbers(path, numbers: dict) -> Path:
    """Write a docs numbers file atomically (sorted keys, one stable text per content)."""
    path = Path(path)
    _atomic_write(path, json.dumps(numbers, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    return path


# ---------------------------------------------------------------------------- renderers
def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _stab(c: dict) -> str:
    from ..claims.stability import stability_text

    return stability_text(c.get("stability") or None) or "not measured"


def _verdict(c: dict) -> str:
    return f"{c['verdict']}: {c['reading']}" if c.get("reading") else c["verdict"]


def _claims_table(n: dict) -> str:
    rows = ["| claim | measured | verdict | stability | holds under |", "|---|---|---|---|---|"]
    for c in n["claims"]:
        rows.append(
            f"| {c['id']} | {_cell(c['measured'])} | {_cell(_verdict(c))} | "
            f"{_cell(_stab(c))} | {_cell(c['protocol'] or '-')} |"
        )
    return "\n".join(rows) + "\n\n" + _source_line(n)


def _study_headline(n: dict) -> str:
    rows = [
        "| claim | the paper says | measured | verdict | stability | holds under |",
        "|---|---|---|---|---|---|",
    ]
    for c in n["claims"]:
        rows.append(
            f"| {c['id']} | {_cell(c['statement'])} | {_cell(c['measured'])} | "
            f"{_cell(_verdict(c))} | {_cell(_stab(c))} | {_cell(c['protocol'] or '-')} |"
        )
    return "\n".join(rows) + "\n\n" + _source_line(n)


def _stability_list(n: dict) -> str:
    lines = [f"- **{c['id']}** {c['verdict']}: {_stab(c)}" for c in n["claims"]]
    return "\n".join(lines) + "\n\n" + _source_line(n)


def _source_line(n: dict) -> str:
    return (
        f"*Generated from `{DOCS_NUMBERS.as_posix()}` (`{n.get('command', 'vqtam paper')}`, "
        f"{n.get('n_seeds')} seeds x 4 eights, base seed {n.get('base_seed')}); rewrite with "
        "`vqtam paper --update-docs`.*\n"
    )


def _claim_paragraph(n: dict, cid: str) -> str:
    for c in n["claims"]:
        if c["id"] == cid:
            text = f"**{cid} {_verdict(c)}** ({_stab(c)}). Measured: {c['measured']}."
            if c.get("details"):
                text += f" {c['details']}"
            return text + "\n\n" + _source_line(n)
    raise ValueError(f"block claim:{cid}: no claim {cid!r} in the numbers")


#: Block name -> renderer(numbers) -> Markdown ("claim:ID" blocks are rendered by name).
BLOCKS: dict[str, Callable[[dict], str]] = {
    "claims": _claims_table,
    "study-headline": _study_headline,
    "stability": _stability_list,
}


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``name`` (ends with a newline)."""
    if name.startswith("claim:"):
        return _claim_paragraph(numbers, name.split(":", 1)[1])
    if name not in BLOCKS:
        raise ValueError(f"block must be one of {sorted(BLOCKS)} or claim:ID, got {name!r}")
    return BLOCKS[name](numbers)


# ---------------------------------------------------------------------------- files
def update_text(text: str, numbers: dict) -> str:
    """``text`` with every block's body replaced by its rendering; unbalanced marks raise."""
    marks = _ANY_MARK.findall(text)
    found = _BLOCK.findall(text)
    if len(marks) != 2 * len(found):
        raise ValueError(
            f"markers must come in begin/end pairs of one name, got {len(marks)} markers "
            f"for {len(found)} blocks"
        )
    return _BLOCK.sub(lambda m: m.group(1) + render(m.group("name"), numbers) + m.group(4), text)


def doc_files(root) -> list[Path]:
    """README.md and docs/*.md under ``root``."""
    root = Path(root)
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))] if p.exists()]


def check_docs(root, numbers: dict) -> list[str]:
    """Every block of the docs that differs from its rendering: ``"file: block"`` lines."""
    out = []
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        for m in _BLOCK.finditer(text):
            if m.group("body") != render(m.group("name"), numbers):
                out.append(f"{path.name}: {m.group('name')}")
        if _ANY_MARK.search(text) and len(_ANY_MARK.findall(text)) != 2 * len(
            _BLOCK.findall(text)
        ):
            out.append(f"{path.name}: unbalanced markers")
    return out


def check_markers(root) -> None:
    """Raise ``ValueError`` naming the file when a doc's markers are unbalanced or unknown."""
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        n_marks, blocks = len(_ANY_MARK.findall(text)), _BLOCK.findall(text)
        if n_marks != 2 * len(blocks):
            raise ValueError(
                f"{path.name}: markers must come in begin/end pairs of one name, got "
                f"{n_marks} markers for {len(blocks)} blocks"
            )
        for name in (m[1] for m in blocks):
            if not (name.startswith("claim:") or name in BLOCKS):
                raise ValueError(
                    f"{path.name}: block must be one of {sorted(BLOCKS)} or claim:ID, got {name!r}"
                )


def update_docs(root, numbers: dict) -> list[Path]:
    """Rewrite every block of the docs under ``root`` (atomically); the files changed.

    Every file is rendered before any is written, so a bad block changes no file.
    """
    check_markers(root)
    new = {}
    for path in doc_files(root):
        text = path.read_text(encoding="utf-8")
        rendered = update_text(text, numbers)
        if rendered != text:
            new[path] = rendered
    for path, text in new.items():
        _atomic_write(path, text)
    return list(new)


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
