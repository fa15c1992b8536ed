"""The benchmarks' timings the docs quote: ``docs/perf_numbers.json`` and its blocks.

``python benchmarks/bench_core.py --update-docs .`` stores the table it prints (operation,
vqtam, peer, peer value, ratio, target, met?), the batch targets and the conditions of the run
(versions, CPUs, load average, the share of the CPUs other processes took, the date) under the
benchmark's name, and rewrites the ``perf:*`` blocks (:mod:`vqtam.report.docs_blocks`).
A benchmark stores its run with :func:`store_run` (``python benchmarks/bench_loop.py
--update-docs .`` likewise, under ``loop``). Blocks (``perf:BENCH`` and ``perf:BENCH.run``):

- ``perf:BENCH``: the table, as the benchmark printed it (its own columns);
- ``perf:BENCH.run``: the command and the conditions.

Timings depend on the machine and its load: they are rendered with that record and never
compared with a fresh run (a test could only fail on a busy machine).
"""

from __future__ import annotations

__all__ = [
    "BLOCK_NAMES",
    "HEAD",
    "add_update_docs",
    "check_update_docs",
    "publish",
    "render",
    "store_run",
]

#: The blocks rendered here (``perf:BENCH`` or ``perf:BENCH.run``).
BLOCK_NAMES = ("perf:*",)
#: The columns of ``bench_core.py``'s table (a run that stores no ``head`` of its own).
HEAD = ("operation", "vqtam", "peer", "peer value", "ratio", "target", "met?")


def store_run(root, name: str, command: str, rows, *, head=HEAD, notes=(), **conditions):
    """Store one benchmark run under ``name`` in ``ROOT/docs/perf_numbers.json`` and rewrite
    the ``perf:*`` blocks; the files changed.

    Parameters
    ----------
    root : path-like
        The repository root.
    name : str
        The benchmark's name in the blocks (``perf:NAME``).
    command : str
        The command line that produced it.
    rows : list of sequence of str
        The table's rows, formatted as the benchmark prints them.
    head : sequence of str
        The column names.
    notes : sequence of str
        Lines printed under the conditions.
    **conditions
        More conditions of the run (``wall_s`` is expected; versions, thread counts, the
        CPU share other processes took as ``other_cpu_share``); the machine's record
        (:func:`vqtam.report.docs_blocks.machine_record`) is added.
    """
    from pathlib import Path

    from .docs_blocks import FAMILIES, load_numbers, machine_record, update_family

    path = Path(root) / FAMILIES["perf"].numbers
    numbers = load_numbers(path) if path.exists() else {"benchmarks": {}}
    numbers["benchmarks"][name] = {
        "command": command,
        "head": [str(h) for h in head],
        "rows": [[str(c) for c in r] for r in rows],
        "notes": [str(n) for n in notes],
        "conditions": {**machine_record(), **conditions},
    }
    return update_family(root, "perf", numbers)


def add_update_docs(parser, name: str) -> None:
    """Give a benchmark's ``argparse`` parser the ``--update-docs ROOT`` option (block
    ``perf:NAME``)."""
    parser.add_argument(
        "--update-docs",
        metavar="ROOT",
        help=f"store the table in ROOT/docs/perf_numbers.json and rewrite the perf:{name} blocks",
    )


def check_update_docs(args) -> None:
    """Before the long work: the docs under ``--update-docs`` have balanced perf markers."""
    if getattr(args, "update_docs", None) is not None:
        from .docs_blocks import check_markers

        check_markers(args.update_docs, ["perf"])


def publish(args, name: str, script: str, argv, rows, **kwargs) -> None:
    """Store a benchmark's run when ``--update-docs`` was given (:func:`store_run`) and print
    the files rewritten; ``script`` is its path from the repository root, ``argv`` its
    arguments (None: ``sys.argv[1:]``)."""
    if getattr(args, "update_docs", None) is None:
        return
    import sys

    words = list(sys.argv[1:] if argv is None else argv)
    command = " ".join(["python", script, *words])
    for p in store_run(args.update_docs, name, command, rows, **kwargs):
        print(f"docs: rewrote {p}")


def _table(rows: list[list[str]], head=HEAD) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _run(bench: dict) -> str:
    from .docs_blocks import machine_text

    t = bench["conditions"]
    other = t.get("other_cpu_share")
    other = (
        ""
        if "other_cpu_share" not in t
        else ", other processes took "
        + ("an unmeasured share" if other is None else f"{100 * other:.0f} %")
        + " of the CPUs during the run (figures are unreliable above about 10 %)"
    )
    versions = ", ".join(f"{k} {v}" for k, v in sorted(t.get("versions", {}).items()))
    notes = "".join(f"\n- {line}" for line in bench.get("notes", []))
    return (
        f"`{bench['command']}` on {t['date']}: {machine_text(t)}{other}, benchmark wall time "
        f"{t['wall_s']:.1f} s; Python {t['python']}{', ' + versions if versions else ''}."
        f"{notes}"
    )


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``perf:BENCH`` or ``perf:BENCH.run``."""
    from .docs_blocks import render_entry

    return render_entry(
        name,
        numbers.get("benchmarks", {}),
        lambda bench: {
            "": lambda: _table(bench["rows"], bench.get("head", HEAD)),
            "run": lambda: _run(bench),
        },
        lambda _, bench: (
            "Generated from `docs/perf_numbers.json` (machine-dependent; never checked against "
            f"a fresh run); rewrite with `{bench['command']}`."
        ),
        key="benchmark",
        pattern="perf:BENCH or perf:BENCH.run",
    )
