"""The command line's one error class: what the user can fix, printed as one line."""

from __future__ import annotations

__all__ = ["CLIError"]


class CLIError(Exception):
    """An error the user can fix; printed without a traceback, exit status 2."""
