"""Eq. (2)'s last resort, inside the step's one budget: ask the planner again.

When no re-initialised parameter set of a step is feasible, the planner is asked again with
that transition (stance foot -> foothold) excluded, and the alternative is evaluated and
optimised like the first. This happens a bounded number of times, and only while a search
(its own time limit) and two predictions of a step still fit in the budget that the first
optimisation already draws from: the whole planning of a step (A*, pattern, evaluation,
optimisation and these replans) shares one budget of one step time. An alternative is
adopted only when it is feasible and the caller accepts it (it still heads for the goal);
otherwise the first plan's best predicted set is executed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass
class ReplanOutcome:
    """The plan to execute, its optimisation result and how often the planner was asked."""

    plan: Any
    opt: Any
    replans: int


def optimise_with_replans(
    plan,
    optimise: Callable[[Any], Any],
    replan: Callable[[Any], Any | None],
    adopt: Callable[[Any], bool],
    budget,
    search_s: float,
    max_replans: int,
    enabled: bool = True,
) -> ReplanOutcome:
    """Optimise `plan`; while its result is infeasible, ask for alternatives.

    Args:
        plan: The planner's plan of the step.
        optimise: plan -> an optimisation result with ``.result.feasible_opt``; it charges
            `budget` (the same object for every call).
        replan: the plan last asked about -> an alternative with that plan's first
            transition excluded (exclusions accumulate), or None when there is none.
        adopt: Whether a feasible alternative may be executed.
        budget: The step's budget (`optimizer.budget`), with ``allows_extra``.
        search_s: Most wall time one replanning search takes [s] (0 when it is bounded
            by a count).
        max_replans: Most alternatives asked for.
        enabled: False (heuristic mode): no replans.
    """
    opt = optimise(plan)
    asked = plan
    replans = 0
    while (
        enabled
        and not opt.result.feasible_opt
        and replans < max_replans
        and budget.allows_extra(search_s, 2)
    ):
        replans += 1
        alternative = replan(asked)
        if alternative is None:
            break
        asked = alternative
        alt = optimise(alternative)
        if alt.result.feasible_opt and adopt(alternative):
            plan, opt = alternative, alt
    return ReplanOutcome(plan, opt, replans)
