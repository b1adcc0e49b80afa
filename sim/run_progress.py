"""`lola run`'s progress bar: the steps walked of the steps to the goal, and what the robot's
software is doing during the long phases.

The bar counts the executed steps against the steps to the goal of the latest plan
(:attr:`planner.footstep_plan.FootstepPlan.steps_to_goal`: the executed steps plus the
footholds still planned, also beyond the horizon); a plan that does not know its length
(a partial plan) leaves the total as it was. When the goal is reached the bar ends at
100 %; any other end (unreachable, a fall, the time limit, Ctrl-C) leaves it where it
stands, and its last line names the reason. The status after the bar names the phase: the
standing first plan (with its own limit, `planner.astar_config.AStarConfig.first_plan_time_s`),
a standing search after a stop, the optimisation of a step, a re-plan. It is written to
stderr, never inside the control tick; ``enabled=False`` (`--quiet`) silences it.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

#: The bar's layout: percentage, bar, steps walked of the steps to the goal, the status.
BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n}/{total} steps{postfix}"
#: The layout while no plan has said how far the goal is.
COUNT_FORMAT = "{desc}: {n} steps{postfix}"


class RunProgress:
    """The progress bar of one episode (module docstring).

    Args:
        name: The scene's name, the bar's label.
        enabled: Show it (False: `--quiet`).
        file: Where it is written (default stderr).
    """

    def __init__(self, name: str, enabled: bool = True, file=None) -> None:
        self.enabled = enabled
        self.total: int | None = None
        self.t_s = 0.0
        self.phase = ""
        self.bar = tqdm(
            total=None,
            desc=name,
            unit="step",
            disable=not enabled,
            file=file if file is not None else sys.stderr,
            bar_format=COUNT_FORMAT,
            dynamic_ncols=True,
        )

    def status(self, phase: str) -> None:
        """Name what the robot's software does now (shown at once)."""
        self.phase = phase
        self._show()

    def planned(self, step_index: int, steps_to_goal: int | None) -> None:
        """The plan of step `step_index` (steps executed before it) knows `steps_to_goal`
        steps to the goal (None: it does not)."""
        if steps_to_goal is None:
            return
        self.total = step_index + max(steps_to_goal, 0)
        if self.enabled:
            self.bar.total = self.total
            self.bar.bar_format = BAR_FORMAT
        self._show()

    def walked(self, steps: int, t_s: float) -> None:
        """`steps` steps executed by sim time `t_s` [s]."""
        self.t_s = t_s
        if self.total is not None and steps > self.total:
            self.total = steps  # walked past a total that a later plan did not renew
        if self.enabled:
            self.bar.n = steps
            if self.total is not None:
                self.bar.total = self.total
        self._show()

    def finish(self, steps: int, t_s: float, reached_goal: bool, stop_reason: str | None) -> str:
        """The episode ended after `steps` steps at sim time `t_s` [s]; returns the bar's
        last status."""
        self.t_s = t_s
        if reached_goal:
            self.total = steps
            phase = "goal reached"
        else:
            phase = f"stopped: {stop_reason}"
        if self.enabled:
            self.bar.n = steps
            if reached_goal:
                self.bar.total = steps
                self.bar.bar_format = BAR_FORMAT
        self.phase = phase
        self._show()
        self.bar.close()
        return phase

    def _show(self) -> None:
        if not self.enabled:
            return
        text = f"t = {self.t_s:.1f} s"
        if self.phase:
            text += f", {self.phase}"
        self.bar.set_postfix_str(text, refresh=True)


__all__ = ["BAR_FORMAT", "RunProgress"]
