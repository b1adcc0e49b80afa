"""Explicit footsteps: a scene file's ``[[footsteps]]`` list as a ``FootstepPlanner``.

The list is user input, so it is validated on construction (feet alternate) and on the first
call to :meth:`ExplicitFootsteps.plan` (the first step uses the current swing foot). The
planner keeps an index of consumed steps that the caller advances with
:meth:`ExplicitFootsteps.consume` after each executed step; it is not advanced by matching
the feet, because a simulated foot never lands exactly where it was sent and a pushed
robot may not have landed where planned at all. As a guard against a forgotten
``consume``, :meth:`~ExplicitFootsteps.plan` checks that the swing foot is the foot of the
next remaining step.

A step's ``clearance`` (scene key; :attr:`scenes.Footstep.clearance_m`) becomes its swing
dz (:attr:`~planner.footstep_plan.Foothold.swing`); a clearance above the nominal dz
(:data:`~planner.swing_parameters.NOMINAL_DZ_M`) marks the foothold a step-over
(:attr:`~planner.footstep_plan.Foothold.step_over`): the list carries no obstacle geometry,
and a scene raises the swing of a step exactly where it steps over something.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from planner.exceptions import PlanningError
from planner.foothold_support import EDGE_MARGIN_M, overlapping_tops, support_height_m
from planner.footstep_plan import FixedFootstepsMixin, Foothold, FootstepPlan, goal_reached
from planner.swing_parameters import SwingParameters
from scenes import Footstep, Obstacle, Pose2D
from scenes.surfaces import walkable_tops


def _step_heights(steps, floor_z: float, surfaces: Sequence[Obstacle]) -> list[float]:
    """Each step's sole height [m]: `floor_z` without walkable surfaces, else `floor_z` plus
    the height of the surface it stands on fully (`planner.foothold_support`; the tops'
    heights are measured from the floor, z = 0 in every scene)."""
    if not walkable_tops(surfaces):
        return [floor_z] * len(steps)
    heights = []
    for i, step in enumerate(steps):
        x, y, yaw = step.pose.x, step.pose.y, step.pose.yaw
        z = support_height_m(surfaces, x, y, yaw)
        if z is None:
            tops = ", ".join(
                f"{o.name!r} ({o.top_z_m:g} m)" for o in overlapping_tops(surfaces, x, y, yaw)
            )
            raise PlanningError(
                f"footsteps[{i}] ({step.foot} at [{x:g}, {y:g}]) is not fully on one "
                f"surface: its sole, grown by {EDGE_MARGIN_M:g} m, reaches over {tops} without "
                "lying inside the highest; place the whole sole at least "
                f"{EDGE_MARGIN_M:g} m inside a walkable top, or that far from every top"
            )
        heights.append(floor_z + z)
    return heights


class ExplicitFootsteps(FixedFootstepsMixin):
    """Replays a fixed list of footsteps; a ``FootstepPlanner``.

    Args:
        footsteps: The steps in order, each a :class:`scenes.Footstep` (sole pose x [m],
            y [m], yaw [rad] in the world frame; optional ``clearance_m`` [m]: the
            swing's dz, see the module docstring).
        floor_z: Height of the floor under every step in [m].
        surfaces: The scene's obstacles: a step on a walkable top
            (`scenes.surfaces`) stands at its height above `floor_z`.

    Raises:
        PlanningError: A step is not a ``Footstep``, two consecutive steps use the same foot,
            a step is not fully on one surface (`planner.foothold_support`), or ``floor_z``
            is not finite.
    """

    def __init__(
        self,
        footsteps: Sequence[Footstep],
        floor_z: float = 0.0,
        surfaces: Sequence[Obstacle] = (),
    ) -> None:
        if not math.isfinite(floor_z):
            raise PlanningError(f"floor_z must be finite, got {floor_z!r}")
        steps = tuple(footsteps)
        for i, step in enumerate(steps):
            if not isinstance(step, Footstep):
                raise PlanningError(
                    f"footsteps[{i}] must be a scenes.Footstep, got {type(step).__name__} {step!r}"
                )
            if i > 0 and step.foot == steps[i - 1].foot:
                raise PlanningError(
                    f"footsteps[{i}] uses the {step.foot} foot like footsteps[{i - 1}]; "
                    "explicit footsteps must alternate between left and right"
                )
        heights = _step_heights(steps, float(floor_z), surfaces)
        self._footholds = tuple(
            Foothold(
                foot=s.foot,
                x=s.pose.x,
                y=s.pose.y,
                z=z,
                yaw=s.pose.yaw,
                swing=None if s.clearance_m is None else SwingParameters(dz_m=s.clearance_m),
            )
            for s, z in zip(steps, heights, strict=True)
        )
        self._consumed = 0
        self._planned = False  # plan() has returned a plan since the last consume()

    @property
    def footholds(self) -> tuple[Foothold, ...]:
        """All steps as footholds, consumed or not."""
        return self._footholds

    @property
    def consumed(self) -> int:
        """Number of steps already executed (advanced by :meth:`consume`)."""
        return self._consumed

    @property
    def remaining(self) -> tuple[Foothold, ...]:
        """The steps not yet consumed, next one first."""
        return self._footholds[self._consumed :]

    def consume(self, n: int = 1) -> None:
        """Mark the next ``n`` steps as executed.

        Raises:
            PlanningError: ``n`` is negative or more than the remaining steps.
        """
        left = len(self._footholds) - self._consumed
        if isinstance(n, bool) or not isinstance(n, int) or n < 0 or n > left:
            raise PlanningError(
                f"consume(n) needs an integer 0 <= n <= {left} (steps remaining of "
                f"{len(self._footholds)}), got {n!r}"
            )
        self._consumed += n
        self._planned = False

    def step_taken(self) -> None:
        """The next step was executed: :meth:`consume` it."""
        self.consume()

    def check_first_swing(self, swing_foot: str) -> None:
        """The check of the first :meth:`plan`, made before it (`lola validate`, the
        episode's set-up): the list's first step must use `swing_foot`, the foot that the
        first step swings.

        Raises:
            PlanningError: The list starts with the other foot.
        """
        if self._footholds and self._footholds[0].foot != swing_foot:
            raise PlanningError(
                f"footsteps[0] is for the {self._footholds[0].foot} foot, but the first step "
                f"must use the swing foot ({swing_foot}); start the list with a "
                f"{swing_foot} step"
            )

    def plan(self, stance: Foothold, swing: Foothold, goal: Pose2D, max_steps: int) -> FootstepPlan:
        """The remaining steps, at most ``max_steps``.

        ``reached_goal`` is whether the midpoint of the final two feet (the last two steps
        of the list, or the stance / swing foot when fewer remain) is within
        ``goal_reached``'s tolerance of ``goal``; reason "goal", else "end_of_footsteps",
        or "horizon" (reached_goal False) when ``max_steps`` cuts the list.

        Raises:
            PlanningError: The next remaining step is not for the swing foot (at the first call:
                the list starts with the wrong foot; after a plan: a missing
                :meth:`consume`), or
                max_steps is negative.
        """
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
            raise PlanningError(f"max_steps must be an integer >= 0, got {max_steps!r}")
        remaining = self.remaining
        if remaining and remaining[0].foot != swing.foot:
            i = self._consumed
            if i == 0 and not self._planned:
                self.check_first_swing(swing.foot)
            else:
                problem = (
                    f"footsteps[{i}] is for the {remaining[0].foot} foot, but the swing foot "
                    f"is {swing.foot}; was consume() called once after each executed step? "
                    f"({i} of {len(self._footholds)} consumed)"
                )
                raise PlanningError(problem)
        self._planned = True
        # The feet after the last step: the last two footholds of the whole sequence of
        # feet (stance, swing's current place is replaced by the steps).
        feet = (swing, stance, *remaining)
        reached = goal_reached(feet[-1], feet[-2], goal)
        to_goal = len(remaining) if reached else None
        if len(remaining) > max_steps:
            return FootstepPlan(remaining[:max_steps], False, "horizon", to_goal)
        return FootstepPlan(remaining, reached, "goal" if reached else "end_of_footsteps", to_goal)


__all__ = ["ExplicitFootsteps"]
