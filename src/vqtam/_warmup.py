"""``python -m vqtam._warmup``: the old private entry point of ``vqtam warmup`` (kept working).

The public verb is ``vqtam warmup`` (:mod:`vqtam.warmup`).
"""

from __future__ import annotations

import sys


def main() -> int:
    """Run ``vqtam warmup``."""
    from vqtam.cli import main as cli_main

    return cli_main(["warmup"])


if __name__ == "__main__":
    sys.exit(main())
