"""The registry of the docs' number families and the rendering of their blocks.

One :class:`Family` per command that measures numbers quoted in the docs (:data:`FAMILIES`):
its committed numbers file, its commands, and the renderer module whose ``render(name,
numbers)`` writes a block's Markdown and whose ``BLOCK_NAMES`` lists the blocks it renders.
:func:`render` routes a block to its family's renderer; :func:`render_entry` and
:func:`machine_text` are what the renderers share. The renderer modules are named by string
and imported only when a block of theirs is met, so this module (the generic layer) depends
on none of them. Reading and rewriting the files (markers, numbers files, the check and the
``python -m`` entry point) is :mod:`vqtam.report.docs_blocks`, which re-exports these names.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass

__all__ = [
    "FAMILIES",
    "Family",
    "block_names",
    "family_of",
    "is_known_block",
    "machine_text",
    "render",
    "render_entry",
]


@dataclass(frozen=True)
class Family:
    """One kind of measured numbers in the docs.

    Attributes
    ----------
    name : str
        The blocks' prefix (``"lfd"`` for ``lfd:headline``; ``"study"`` has no prefix).
    numbers : str
        The committed numbers file, relative to the repository root.
    commands : tuple of str
        The commands that measure them and rewrite the blocks, run at the repository root
        (``./run docs FAMILY`` runs them; a family may store several runs in its file).
    renderer : str
        The module with ``render(name, numbers)`` and ``BLOCK_NAMES``.
    timings : bool
        The numbers hold wall or CPU times: machine-dependent, rendered with the machine,
        never checked against a fresh run.
    """

    name: str
    numbers: str
    commands: tuple[str, ...]
    renderer: str
    timings: bool = False


#: Family name -> :class:`Family`. One per command that measures numbers quoted in the docs.
FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            "study",
            "docs/study_numbers.json",
            ("vqtam paper --update-docs .",),
            "vqtam.study.report.docs_blocks",
        ),
        Family(
            "lfd",
            "docs/lfd_numbers.json",
            ("vqtam bench-lfd --update-docs . --out lfd-report",),
            "vqtam.lfd.docs_numbers",
            timings=True,
        ),
        Family(
            "dense",
            "docs/dense_numbers.json",
            (
                "python examples/sim_dense_eight.py --memory-sweep --ablations --update-docs .",
                "python examples/sim_dense_eight.py --torque-limits auto --docs-run limited "
                "--update-docs .",
                "python examples/sim_dense_eight.py --segment-time 0.25 --memory-per-step 80 "
                "--via-period-ms 25 --models winner-50,winner-200,llm-200,ksom-200 "
                "--docs-run slow --update-docs .",
            ),
            "vqtam.robot.figures.dense_docs",
            timings=True,
        ),
        Family(
            "perf",
            "docs/perf_numbers.json",
            (
                "python benchmarks/bench_core.py --update-docs .",
                "python benchmarks/bench_loop.py --update-docs .",
            ),
            "vqtam.report.perf_docs",
            timings=True,
        ),
    )
}


def family_of(block: str) -> str:
    """The family of block ``block``: its prefix when that names a family, else ``"study"``."""
    head = block.split(":", 1)[0]
    return head if ":" in block and head in FAMILIES else "study"


def _renderer(family: str):
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {sorted(FAMILIES)}, got {family!r}")
    return importlib.import_module(FAMILIES[family].renderer)


def block_names(family: str) -> tuple[str, ...]:
    """The block names family ``family`` renders (``"prefix:*"``: any ``prefix:ARG``)."""
    return tuple(_renderer(family).BLOCK_NAMES)


def is_known_block(block: str) -> bool:
    """Whether ``block`` is a name its family renders (``"prefix:*"`` matches any ARG)."""
    names = block_names(family_of(block))
    return block in names or any(
        n.endswith(":*") and block.startswith(n[:-1]) and len(block) > len(n) - 1 for n in names
    )


def render(block: str, numbers: dict) -> str:
    """The Markdown of block ``block`` from its family's numbers (ends with a newline)."""
    family = family_of(block)
    if not is_known_block(block):
        raise ValueError(
            f"block must be one of {sorted(block_names(family))} (family {family}), got {block!r}"
        )
    text = _renderer(family).render(block, numbers)
    return text if text.endswith("\n") else text + "\n"


def render_entry(
    name: str,
    entries: Mapping[str, dict],
    parts: Callable[[dict], Mapping[str, Callable[[], str]]],
    footer: Callable[[str, dict], str],
    *,
    key: str,
    part: str = "part",
    pattern: str = "",
    last_dot: bool = False,
) -> str:
    """The Markdown of a parametrised block ``FAMILY:KEY.PART`` of a family's renderer.

    Parameters
    ----------
    name : str
        The block's name.
    entries : mapping
        KEY -> the entry the block shows (a benchmark, a run) of the family's numbers.
    parts : callable (entry) -> mapping
        The entry's parts: PART -> a callable giving its Markdown (``""``: the block without
        ``.PART``).
    footer : callable (KEY, entry) -> str
        The line under the body, in italics (where the numbers come from, how to rewrite).
    key, part : str
        What KEY and PART are called in the error naming a bad one.
    pattern : str
        The block's form, for that error (``"dense:RUN.TABLE"``).
    last_dot : bool
        Split KEY from PART at the last dot (default: the first).
    """
    what = name.split(":", 1)[1]
    entry_key, _, part_name = what.rpartition(".") if last_dot else what.partition(".")
    shown = f" ({pattern})" if pattern else ""
    if entry_key not in entries:
        raise ValueError(
            f"block {name}: {key} must be one of {sorted(entries)}{shown}, got {entry_key!r}"
        )
    entry = entries[entry_key]
    bodies = parts(entry)
    if part_name not in bodies:
        raise ValueError(
            f"block {name}: {part} must be one of {sorted(bodies)}{shown}, got {part_name!r}"
        )
    return f"{bodies[part_name]()}\n\n*{footer(entry_key, entry)}*\n"


def machine_text(conditions: Mapping, missing: str = "-") -> str:
    """``"2 CPUs (x86_64), load average 1.2/0.8/0.5 (1/5/15 min)"`` from a
    :func:`machine_record` (``missing``: the load when none was recorded)."""
    load = conditions.get("load_average")
    load = "/".join(f"{x:g}" for x in load) if load else missing
    return (
        f"{conditions['cpus']} CPUs ({conditions['processor']}), load average {load} (1/5/15 min)"
    )
