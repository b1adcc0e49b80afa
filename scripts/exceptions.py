"""Exceptions of the command line."""

from __future__ import annotations

from scenes.exceptions import LolaError


class UsageError(LolaError):
    """Bad input from the command line; printed as one line, exit code 2."""
