"""The planner's error: bad planning input or a planning problem.

`PlanningError` sits under the project's base error (:class:`scenes.exceptions.LolaError`),
so the command line reports it in one line. It is also a ValueError, as the planner's checks
raised before, so callers that caught ValueError keep working. The collocation's failure
(:class:`planner.collocation.CollocationError`) is one of them.
"""

from __future__ import annotations

from scenes.exceptions import LolaError


class PlanningError(LolaError, ValueError):
    """Bad input to a planner (footholds, limits, configs, swing parameters, splines) or a
    plan that cannot be made; the message is one line naming the bad value and the valid
    alternatives."""


__all__ = ["PlanningError"]
