"""Compare two runs' ``numbers.json`` (``vqtam paper --out A`` and ``--out B``) value for value.

Usage::

    python benchmarks/same_numbers.py A/numbers.json B/numbers.json

Every number, string and list of the two files must be identical, bit for bit, except what a
run measures of the machine rather than of the robot: wall-clock and CPU times (keys ending in
``_s``, ``_ms``, ``_us``, with or without ``_median``, keys with ``seconds``, the whole
``timings_s`` block and the ``timings`` table, whose parts are named by how the run was
laid out, the budget table's shares of those times, ``*_share_pct``, and the whole
budget tables, ``budget`` and ``runs_budget``: they also count the trials that compiled numba
kernels, which depends on the machine's cache, not on the robot) and the ``command`` line (its
``--out`` differs). CI runs the quick study
under the default OpenBLAS kernel and under ``OPENBLAS_CORETYPE=Sandybridge`` and compares the
two with this script (issue 20). Exit status 0 when they agree, 1 with one line per difference
(at most 40) otherwise, 2 on a usage error.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

_TIMING = re.compile(
    r"(^|_)(s|ms|us)(_median)?$|_share_pct$|seconds|^timings_s$|^command$"
    r"|^(runs_)?budget$|^timings$"
)


def is_timing(key: str) -> bool:
    """Whether ``key`` names a measurement of the machine (a time), not of the robot."""
    return bool(_TIMING.search(key))


def differences(a, b, path: str = "") -> list[str]:
    """Paths where ``a`` and ``b`` differ (timing keys skipped), with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if is_timing(k):
                continue
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'B' if k not in a else 'A'}")
                continue
            out.extend(differences(a[k], b[k], f"{path}/{k}"))
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items against {len(b)}"]
        out = []
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            out.extend(differences(x, y, f"{path}[{i}]"))
        return out
    same = a == b or (
        isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    )
    return [] if same else [f"{path}: {a!r} against {b!r}"]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: same_numbers.py A/numbers.json B/numbers.json", file=sys.stderr)
        return 2
    try:
        a, b = (json.loads(Path(p).read_text()) for p in args)
    except (OSError, ValueError) as exc:
        print(f"same_numbers.py: cannot read the two files: {exc}", file=sys.stderr)
        return 2
    diff = differences(a, b)
    for line in diff[:40]:
        print(line)
    if diff:
        print(f"{len(diff)} values differ between {args[0]} and {args[1]}")
        return 1
    print(f"identical (timings aside): {args[0]} and {args[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
