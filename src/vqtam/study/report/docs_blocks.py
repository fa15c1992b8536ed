"""The docs quote the run: blocks between markers, rewritten from the study's numbers.

Every study number in the README and ``docs/*.md`` sits between two markers::

    <!-- vqtam:begin claims -->
    ... generated, never typed ...
    <!-- vqtam:end claims -->

(the generic markers of :mod:`vqtam.report.docs_blocks`, family ``study``) and is
rendered by :func:`render` from a *docs numbers* file (:func:`doc_numbers`: the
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

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ...report import docs_blocks as _generic

__all__ = [
    "BLOCKS",
    "BLOCK_NAMES",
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


load_numbers = _generic.load_numbers
write_numbers = _generic.write_numbers
doc_files = _generic.doc_files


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


#: The names this family renders (for :mod:`vqtam.report.docs_blocks`).
BLOCK_NAMES = (*BLOCKS, "claim:*")


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``name`` (ends with a newline)."""
    if name.startswith("claim:"):
        return _claim_paragraph(numbers, name.split(":", 1)[1])
    if name not in BLOCKS:
        raise ValueError(f"block must be one of {sorted(BLOCKS)} or claim:ID, got {name!r}")
    return BLOCKS[name](numbers)


# ---------------------------------------------------------------------------- files
# The markers, the checks and the atomic rewrites are the generic ones
# (:mod:`vqtam.report.docs_blocks`, one registry for every family); these keep the study's
# names and touch the study's blocks only.
def update_text(text: str, numbers: dict) -> str:
    """``text`` with every study block's body replaced by its rendering; unbalanced marks raise."""
    return _generic.update_text(text, {"study": numbers})


def check_docs(root, numbers: dict) -> list[str]:
    """Every study block of the docs that differs from its rendering: ``"file: block"`` lines."""
    return _generic.check_docs(root, {"study": numbers})


def check_markers(root) -> None:
    """Raise ``ValueError`` naming the file when a doc's markers are unbalanced or unknown."""
    _generic.check_markers(root, ["study"])


def update_docs(root, numbers: dict) -> list[Path]:
    """Rewrite every study block of the docs under ``root`` (atomically); the files changed.

    Every file is rendered before any is written, so a bad block changes no file.
    """
    return _generic.update_docs(root, {"study": numbers})
