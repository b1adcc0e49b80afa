"""What a walking step's planning may spend, so that it ends inside the step's budget.

The planning of a step (footstep search, pattern, prediction, optimisation, replans) shares
one budget: the step's time, or `--budget` (`StepOptimizer.budget_s`). The optimiser's
wall-clock budget (`optimizer.budget`) never starts an integration that would not fit; what
comes before it must leave room for the work that cannot be skipped. So the search of a
walking step gets at most

    budget - elapsed - (pattern + predictions x one integration + finish)

where each cost is the conservative estimate of its :class:`~optimizer.budget.CostRecord`
(the largest cost so far with a margin, `CostRecord.worst_s`): the pattern
(`PlanningUnit.plan` less its search, and what a search took beyond its limit), the
predictions that must follow (the reference prediction of the step; two for a replan) and
the finish (recording the step after its optimisation). The first search of a step does not
know the step's time yet (it depends on the footholds found), so it is bounded with the
scene's shortest step time.

A search that runs out keeps the committed plan while it holds; else the robot does not walk
its partial plan: it stops in a stable stance (the stop's reason :data:`NO_TIME_TO_SEARCH`
when the time left was too short to find any step, :data:`SEARCH_RAN_OUT` otherwise; both
end nothing) and searches on, standing, from its real stance with the first plan's bound.
A standing search that runs out ends the episode ``search_limit`` (`sim.end_conditions`):
the goal was not shown unreachable. A step planned while the robot stands (the first plan,
and the first after a stop) is not racing an executing step: its search has the A*
planner's own limits (the first plan ``first_plan_time_s`` and ``first_plan_expansions``,
also after a stop for :data:`SEARCH_ON`; later ones ``max_time_s``, and the first plan's
expansions once the committed plan no longer holds) and its optimisation the step's whole
budget from the end of the search; the record marks it ``standing``. When a call overruns
anyway (a prediction slower than the margin allows), the step is still executed as
optimised so far, and its record's ``plan_time_s`` exceeds its ``budget_s``: the summary
counts such steps in ``metrics.budget_overruns``.
"""

from __future__ import annotations

from optimizer.budget import CostRecord

#: The reason of the stop made when a walking step's budget left no time to find a step.
NO_TIME_TO_SEARCH = "no_time_to_search"
#: The reason of the stop made when a walking step's search ran out of its bound (time or
#: expansions) without reaching the goal while the committed plan no longer holds: the
#: robot does not walk a partial plan, it stops and searches on standing, from its real
#: stance, with the first plan's bound. Ends nothing.
SEARCH_RAN_OUT = "search_ran_out"
#: Stop reasons that end nothing: the robot comes to rest and plans again, standing.
SEARCH_ON = frozenset({NO_TIME_TO_SEARCH, SEARCH_RAN_OUT})


class PlanningBudget:
    """The measured costs of a step's planning and the time limits they leave (module
    docstring).

    Args:
        clock: The planning's wall clock [s].
        shortest_step_s: The shortest budget a step can have [s] (the scene's shortest step
            time, or `--budget`).
        integration_costs: The optimiser's record of one integration's cost, None without
            an optimiser (no predictions follow the search).
    """

    def __init__(self, clock, shortest_step_s: float, integration_costs: CostRecord | None):
        self.clock = clock
        self.shortest_step_s = shortest_step_s
        self.integration_costs = integration_costs
        self.pattern = CostRecord()
        self.finish = CostRecord()

    def reserve_s(self, predictions: int) -> float:
        """Time to keep for a pattern, `predictions` integrations and the finish [s]."""
        per = 0.0 if self.integration_costs is None else self.integration_costs.worst_s()
        return self.pattern.worst_s() + predictions * per + self.finish.worst_s()

    def search_limit_s(self, start_s: float, budget_s: float, predictions: int) -> float:
        """Most wall time a search begun now may take [s], >= 0: what is left of `budget_s`
        since `start_s` after :meth:`reserve_s`."""
        left = budget_s - (self.clock() - start_s) - self.reserve_s(predictions)
        return max(0.0, left)

    def planned(self, plan_time_s: float, search_time_s: float, limit_s: float | None) -> None:
        """A `PlanningUnit.plan` took `plan_time_s`, its search `search_time_s` [s] of its
        `limit_s` (None: none given). What the search took beyond its limit (its last
        expansion, its setup) counts as the pattern's, so that it is reserved too."""
        granted = search_time_s if limit_s is None else min(search_time_s, limit_s)
        self.pattern.add(max(0.0, plan_time_s - granted))


__all__ = ["NO_TIME_TO_SEARCH", "SEARCH_ON", "SEARCH_RAN_OUT", "PlanningBudget"]
