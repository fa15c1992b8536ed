"""The benchmarks' timings the docs quote: ``docs/perf_numbers.json`` and its blocks.

``python benchmarks/bench_core.py --update-docs .`` stores the table it prints (operation,
vqtam, peer, peer value, ratio, target, met?), the batch targets and the conditions of the run
(versions, CPUs, load average, the share of the CPUs other processes took, the date) under the
benchmark's name, and rewrites the ``perf:*`` blocks (:mod:`vqtam.report.docs_blocks`).
Blocks (``perf:BENCH`` and ``perf:BENCH.run``, BENCH = ``core``):

- ``perf:core``: the table, as the benchmark printed it;
- ``perf:core.run``: the command and the conditions.

Timings depend on the machine and its load: they are rendered with that record and never
compared with a fresh run (a test could only fail on a busy machine).
"""

from __future__ import annotations

__all__ = ["BLOCK_NAMES", "HEAD", "render"]

#: The blocks rendered here (``perf:BENCH`` or ``perf:BENCH.run``).
BLOCK_NAMES = ("perf:*",)
#: The columns of the benchmark's table.
HEAD = ("operation", "vqtam", "peer", "peer value", "ratio", "target", "met?")


def _table(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _run(bench: dict) -> str:
    t = bench["conditions"]
    load = "/".join(f"{x:g}" for x in t["load_average"]) if t.get("load_average") else "-"
    other = t.get("other_cpu_share")
    other = "not measured" if other is None else f"{100 * other:.0f} %"
    versions = ", ".join(f"{k} {v}" for k, v in sorted(t.get("versions", {}).items()))
    notes = "".join(f"\n- {line}" for line in bench.get("notes", []))
    return (
        f"`{bench['command']}` on {t['date']}: {t['cpus']} CPUs ({t['processor']}), load "
        f"average {load} (1/5/15 min), other processes took {other} of the CPUs during the "
        f"run (figures are unreliable above about 10 %), benchmark wall time "
        f"{t['wall_s']:.1f} s; Python {t['python']}, {versions}.{notes}"
    )


def render(name: str, numbers: dict) -> str:
    """The Markdown of block ``perf:BENCH`` or ``perf:BENCH.run``."""
    what = name.split(":", 1)[1]
    bench_name, _, part = what.partition(".")
    benches = numbers.get("benchmarks", {})
    if bench_name not in benches:
        raise ValueError(
            f"block {name}: benchmark must be one of {sorted(benches)}, got {bench_name!r}"
        )
    bench = benches[bench_name]
    if part == "":
        body = _table(bench["rows"])
    elif part == "run":
        body = _run(bench)
    else:
        raise ValueError(f"block {name}: part must be '' or 'run', got {part!r}")
    return (
        f"{body}\n\n*Generated from `docs/perf_numbers.json` (machine-dependent; never checked "
        f"against a fresh run); rewrite with `{bench['command']}`.*\n"
    )
