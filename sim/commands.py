"""Scene commands (`[[commands]]`) during an episode: which are due, and what they change.

Before every step's planning, every command whose time has come (time <= sim time) and that
has not been applied yet is applied, in time order (equal times in file order): it replaces
the goal used for planning and for the goal checks, and/or the desired speed of eq. (9).
summary.json's `commands_applied` lists, per applied command, its time, the sim time it was
applied at and the index of the first step planned with it (None if no step followed).
"""

from __future__ import annotations

from planner.planning_unit import PlanningUnit
from scenes import Command, Pose2D, Scene


def commands_in_time_order(scene: Scene) -> list[Command]:
    """The scene's commands sorted by time (stable: equal times keep the file's order)."""
    return sorted(scene.commands, key=lambda c: c.time_s)


class CommandQueue:
    """The commands still to come and the record of those applied."""

    def __init__(self, scene: Scene) -> None:
        self.pending: list[Command] = commands_in_time_order(scene)
        self.applied: list[dict] = []

    def first_goal(self) -> Pose2D | None:
        """The goal of the first plan if a command at t <= 0 s changes it, else None."""
        return next((c.goal for c in reversed(self.pending) if c.time_s <= 0.0 and c.goal), None)

    def apply_due(
        self, t_s: float, step_index: int, goal: Pose2D, unit: PlanningUnit
    ) -> Pose2D:
        """Apply the commands due at sim time `t_s` [s] before planning step `step_index`:
        set the desired speed of `unit`; return the goal from now on."""
        pending = self.pending
        while pending and pending[0].time_s <= t_s:
            command = pending.pop(0)
            if command.goal is not None:
                goal = command.goal
            if command.velocity_mps is not None:
                unit.set_velocity(command.velocity_mps)
            self.applied.append(
                {
                    "time_s": command.time_s,
                    "applied_at_s": round(float(t_s), 4),
                    "step_index": step_index,
                }
            )
        return goal

    def summary(self, n_steps: int) -> list[dict]:
        """summary.json's `commands_applied` after an episode that planned `n_steps` steps."""
        for entry in self.applied:
            if entry["step_index"] >= n_steps:
                entry["step_index"] = None  # no step was planned after it
        return self.applied
