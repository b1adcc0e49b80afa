"""Progress toward the goal: a robot that steps without getting closer stops.

The episode watches the distance left to the goal after every step,

    remaining = |p_mid - p_goal| + YAW_WEIGHT_M_PER_RAD |yaw_mid - yaw_goal|

(p_mid, yaw_mid: the middle of the two feet; the yaw term counts turning on the spot as
progress). When NO_PROGRESS_STEPS steps in a row, each planned from a partial footstep plan
(reason "limit": the search ran out before the goal), have not brought it PROGRESS_M below
the best so far, the robot stops in a stable stance and the episode ends `unreachable`
(reason "no_progress"). Since a search that runs out is no longer walked (the robot stops
and searches on standing, `sim.step_planning`), a partial plan reaches the robot only as an
optimiser's replan, for one step. Steps of plans that reach the goal may take the feet away
from it for a while (a detour around an obstacle), so for them the window is
NO_PROGRESS_STEPS_FULL steps: a planner that keeps a plan to the goal but steps in place
(seen once: the A* planner's committed plan in front of a 0.10 m deep block) is stopped
too. A new goal (a command) starts the count again; while an obstacle moves the way may
open, so the robot keeps trying.
"""

from __future__ import annotations

import math

from scenes import Pose2D

#: Steps without progress after which the goal counts as unreachable.
NO_PROGRESS_STEPS = 4
#: Steps of any plan without progress after which the goal counts as unreachable.
NO_PROGRESS_STEPS_FULL = 12
#: Least improvement of the remaining distance that counts as progress [m].
PROGRESS_M = 0.05
#: Footstep plan reasons of a plan that does not reach the goal (the A* planner's best
#: partial plan when its search budget ran out).
PARTIAL_REASONS = frozenset({"limit"})
#: Weight of the heading error in the remaining distance [m/rad].
YAW_WEIGHT_M_PER_RAD = 0.3


def remaining_m(feet: dict, goal: Pose2D) -> float:
    """The distance left from the feet (foot name -> Foothold) to `goal` [m] (module
    docstring)."""
    left, right = feet["left"], feet["right"]
    x, y = 0.5 * (left.x + right.x), 0.5 * (left.y + right.y)
    d_yaw = (right.yaw - left.yaw + math.pi) % (2.0 * math.pi) - math.pi
    yaw = left.yaw + 0.5 * d_yaw
    yaw_err = abs((goal.yaw - yaw + math.pi) % (2.0 * math.pi) - math.pi)
    return math.hypot(goal.x - x, goal.y - y) + YAW_WEIGHT_M_PER_RAD * yaw_err


class ProgressMonitor:
    """Counts the steps since the remaining distance last improved (module docstring)."""

    def __init__(self) -> None:
        self.goal: Pose2D | None = None
        self.best_m = math.inf
        self.steps_without = 0
        self.partial = False  # the last step came from a partial footstep plan
        self.full_without = 0  # steps without progress, of any plan

    def planned(self, reason: str) -> None:
        """The footstep plan's reason of the step about to be walked."""
        self.partial = reason in PARTIAL_REASONS

    def stalled(self, feet: dict, goal: Pose2D, obstacles_moving: bool) -> bool:
        """After a step (feet: the planned feet at its end), whether the robot has made no
        progress for NO_PROGRESS_STEPS steps toward `goal`."""
        if goal != self.goal:
            self.goal, self.best_m = goal, math.inf
            self.steps_without = self.full_without = 0
        left = remaining_m(feet, goal)
        if left < self.best_m - PROGRESS_M:
            self.best_m, self.steps_without, self.full_without = left, 0, 0
        else:
            self.full_without += 1
            self.steps_without = self.steps_without + 1 if self.partial else 0
        stalled = (
            self.steps_without >= NO_PROGRESS_STEPS
            or self.full_without >= NO_PROGRESS_STEPS_FULL
        )
        return stalled and not obstacles_moving
