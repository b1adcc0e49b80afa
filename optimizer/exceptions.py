"""Exceptions of the optimiser."""

from __future__ import annotations

from scenes.exceptions import LolaError


class OptimizerError(LolaError, ValueError):
    """An optimiser setting (budget, gradient, parameter set, prediction or line-search
    constants) is invalid. One line naming the bad value and the valid alternatives. A
    ValueError too, so that callers that caught the bare error keep working."""
