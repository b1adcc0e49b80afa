"""When an episode ends, and why (summary.json's `stop_reason`, `fell`, `stop_message`).

- `goal`: the footstep plan has reached the goal, the robot has come to rest and has stood
  still (CoM speed below :data:`STILL_SPEED_MPS`) for :data:`STILL_TIME_S`, and no command
  is pending (a command still to come keeps the episode going: the robot stands and plans
  again after every stop pattern until the command's time, then walks on);
- `fell`: the upper body drops below :data:`FALL_HEIGHT_FRACTION` of its nominal height,
  tilts more than :data:`FALL_TILT_RAD`, or a robot geom other than the soles and toes
  touches the floor;
- `time_limit`: at the sim-time limit, :func:`default_time_limit_s` unless `--time-limit`
  says otherwise;
- `unreachable` (no path to the goal, or steps without progress toward it:
  `sim/progress.py`, reason "no_progress") also waits for pending commands, as `goal` does; in a
  scene with moving obstacles a blocked way may open again, so the robot stands and plans
  again until the time limit instead.

- `interrupted`: the user ended the run (Ctrl-C); summary.json is partial, marked
  ``"interrupted": true``, with what happened up to then.

- `search_limit`: the search from the robot's real stance, standing, ran out of its bound
  (the first plan's `first_plan_expansions` or `first_plan_time_s`) without reaching the
  goal: the goal was not shown unreachable (`unreachable` is reported only when the search
  exhausted its region, or the conservative connectivity test cut the goal off). Like
  `unreachable`, it waits for pending commands and keeps trying while obstacles move.

The stops made when a walking step's search ran out (reasons
`sim.planning_budget.SEARCH_ON`: no time left to find a step, or the search ran out of its
bound) end nothing: the robot comes to rest and searches on, standing.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from scenes import Scene
from sim.collision_monitor import CollisionMonitor
from sim.commands import commands_in_time_order
from sim.planning_budget import SEARCH_ON

FALL_HEIGHT_FRACTION = 0.6
FALL_TILT_RAD = math.radians(45.0)
STILL_SPEED_MPS = 0.02
STILL_TIME_S = 1.0


def default_time_limit_s(scene: Scene) -> float:
    """The sim-time limit [s]: 30 s + 3 x (straight distance to the goal) / v_des + 5 s per
    radian of goal yaw change; with commands, the largest over the commands of (command
    time + the same sum over the path start -> goal -> each commanded goal so far, with the
    slowest v_des so far)."""
    dist = math.hypot(scene.goal.x - scene.start.x, scene.goal.y - scene.start.y)
    dyaw = abs(math.remainder(scene.goal.yaw - scene.start.yaw, 2 * math.pi))
    limit = 30.0 + 3.0 * dist / scene.velocity_mps + 5.0 * dyaw
    goal, v_min = scene.goal, scene.velocity_mps
    for c in commands_in_time_order(scene):
        if c.goal is not None:
            dist += math.hypot(c.goal.x - goal.x, c.goal.y - goal.y)
            dyaw += abs(math.remainder(c.goal.yaw - goal.yaw, 2 * math.pi))
            goal = c.goal
        if c.velocity_mps is not None:
            v_min = min(v_min, c.velocity_mps)
        limit = max(limit, c.time_s + 30.0 + 3.0 * dist / v_min + 5.0 * dyaw)
    return limit


class EndConditions:
    """The end conditions of the module docstring, checked after every control tick.

    Args:
        torso: MuJoCo body id of the upper body.
        torso_z0: Its height at the start [m] (the nominal height).
        monitor: The collision monitor (for the floor touches).
        time_limit_s: The sim-time limit [s].

    Attributes:
        stop_reason: None while the episode goes on, else the summary's `stop_reason`.
        fell: Whether it ended with a fall.
        message: summary.json's `stop_message` ("" unless unreachable).
        still_since: Sim time [s] since which the robot has stood still, None while it
            moves or walks.
    """

    def __init__(
        self, torso: int, torso_z0: float, monitor: CollisionMonitor, time_limit_s: float
    ) -> None:
        self.torso = torso
        self.fall_height_m = FALL_HEIGHT_FRACTION * torso_z0
        self.monitor = monitor
        self.time_limit_s = time_limit_s
        self.stop_reason: str | None = None
        self.fell = False
        self.message = ""
        self.still_since: float | None = None

    def walking(self) -> None:
        """A walking step was planned (again, after a command): a new rest must be seen."""
        self.still_since = None

    def after_tick(
        self, data: mujoco.MjData, plan, commands_pending: bool, obstacles_moving: bool
    ) -> bool:
        """Check the state after a tick of `plan` (the planning unit's StepPlan); True when
        the ticks of its pattern end here (with a stop reason, or to plan again)."""
        torso = self.torso
        R = data.xmat[torso].reshape(3, 3)
        tilt = math.acos(max(-1.0, min(1.0, R[2, 2])))
        if (
            data.xpos[torso][2] < self.fall_height_m
            or tilt > FALL_TILT_RAD
            or self.monitor.floor_touching  # measured by this tick's monitor update
        ):
            self.stop_reason, self.fell = "fell", True
            return True
        if data.time >= self.time_limit_s:
            self.stop_reason = "time_limit"
            return True
        if not plan.is_stop:
            return False
        speed = float(np.linalg.norm(data.subtree_linvel[torso][:2]))
        if speed >= STILL_SPEED_MPS:
            self.still_since = None
            return False
        self.still_since = data.time if self.still_since is None else self.still_since
        if data.time - self.still_since < STILL_TIME_S or commands_pending:
            return False
        if plan.footsteps.reached_goal:
            self.stop_reason = "goal"
        elif plan.footsteps.reason in SEARCH_ON:
            pass  # at rest: plan again, standing
        elif not obstacles_moving:  # (else a moving obstacle may open the way again: stand
            # and plan again, up to the time limit)
            self._not_reached(plan.footsteps.reason, ": the robot stopped in a stable stance")
        return True

    def after_stop(self, plan, commands_pending: bool, obstacles_moving: bool) -> None:
        """After a stop pattern ran out without an end: unreachable if the plan does not
        reach the goal and nothing (a command, a moving obstacle) may change that."""
        if (
            not plan.footsteps.reached_goal
            and self.stop_reason is None
            and plan.footsteps.reason not in SEARCH_ON
            and not commands_pending
            and not obstacles_moving
        ):
            self._not_reached(plan.footsteps.reason, "")

    def interrupted(self, t_s: float) -> None:
        """The user ended the run (Ctrl-C) at sim time `t_s` [s]."""
        self.stop_reason = "interrupted"
        self.message = f"interrupted (Ctrl-C) at t = {t_s:.2f} s; summary.json is partial"

    def _not_reached(self, reason: str, where: str) -> None:
        """End `search_limit` when the standing search ran out (footstep reason "limit"),
        else `unreachable`; the message names the reason."""
        if reason == "limit":
            self.stop_reason = "search_limit"
            self.message = (
                "goal not reached: the search from the robot's stance ran out of its bound "
                f"(reason limit), the goal was not shown unreachable{where}"
            )
        else:
            self.stop_reason = "unreachable"
            self.message = f"goal unreachable ({reason}){where}"
