"""Footsteps in free space: walk the point between the feet to a goal pose.

:class:`FreeSpaceFootsteps` knows no obstacles. It lays a path for the *midpoint* (the point
midway between the feet, heading = mean foot yaw) from the current stance to the goal and
puts the feet on it, alternately, ``nominal_width_m / 2`` to the left and right of the path at
its local heading.

Path (all poses in the world frame, [m, m, rad]):

* It starts at the *closed stance* of the stance foot: the midpoint the robot would have if
  the swing foot stood parallel beside the stance foot at nominal width. For a robot
  standing with its feet together this is the current midpoint; mid-stride it lies beside
  the stance foot. Starting there puts the stance foot exactly on the path, so a step back
  beside it is always reachable, and replanning from a foothold of an earlier plan starts
  on that plan's path.
* Goal ahead (bearing within ``max_curve_bearing_rad`` of the heading, goal yaw within
  ``max_curve_arrival_rad`` of the bearing) and not close-but-turned: one cubic Hermite
  curve with tangents along the start and goal headings, each ``tangent_scale`` times the
  distance long (a straight line for an aligned goal).
* Goal within ``shuffle_radius_m``: one segment that interpolates position and yaw
  linearly (turning on the spot, side steps, short steps back).
* Otherwise (goal behind or beside, or close but turned): turn on the spot towards the
  goal, walk straight to it, turn on the spot to the goal yaw.

Footholds: each segment has a nominal advance per step (equal steps of at most
``max_step_length_m`` of path length, or ``max_turn_rad`` of yaw when turning); a foothold
that :func:`~planner.footstep_plan.step_is_reachable` rejects is pulled back along the path
by bisection towards the stance foot's own path point, where the step (parallel beside the
stance) is always reachable. That cut is what produces the turning pattern: the outward step
of the leading foot turns by up to ``max_turn_rad``, the following inward step by up to
``max_inward_turn_rad``. A foothold never jumps over a segment's end. The last step closes
the feet: both stand parallel at nominal width about the goal pose.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

import numpy as np

from planner.exceptions import PlanningError
from planner.footstep_plan import (
    FixedFootstepsMixin,
    Foothold,
    FootstepLimits,
    FootstepPlan,
    foothold_at,
    goal_reached,
    other_foot,
    step_in_stance_frame,
    step_is_reachable,
    wrap_angle,
)
from scenes import Pose2D

# Samples of a Hermite curve for its arc-length table.
_CURVE_SAMPLES = 256
# Bisection iterations for a foothold cut back along the path (resolution 2^-30 of a step).
_BISECTION_ITERATIONS = 30
# Nominal advances are shrunk by this factor so that a step planned exactly on a limit is
# not lost to rounding.
_LIMIT_MARGIN = 1.0 - 1e-7
# A nominal advance that ends this close to a segment's end (in t) lands on the end, so that
# rounding in k * dt does not add a tiny extra step.
_END_SNAP = 1e-9
# Segments shorter than this [m] and turning less than this [rad] are dropped.
_NEGLIGIBLE = 1e-9
#: Most steps a plan walks along its path to count its ``steps_to_goal``; a longer path
#: leaves it None.
COUNTED_STEPS = 10_000


class _Segment(abc.ABC):
    """A piece of the midpoint path, parameterised by t in [0, 1]."""

    dt: float  # nominal advance of t per step, in (0, 1]
    length: float  # size used to drop empty segments: [m] of path plus [rad] of turn

    @abc.abstractmethod
    def pose(self, t: float) -> tuple[float, float, float]:
        """Midpoint (x [m], y [m], yaw [rad], yaw continuous along the path) at ``t``."""


class _Blend(_Segment):
    """Position and yaw interpolated linearly: a turn on the spot or a short shuffle."""

    def __init__(self, start: Pose2D, end: Pose2D, limits: FootstepLimits) -> None:
        self.x0, self.y0, self.yaw0 = start.x, start.y, start.yaw
        self.dx, self.dy = end.x - start.x, end.y - start.y
        self.dyaw = wrap_angle(end.yaw - start.yaw)
        # FreeSpaceFootsteps checks max_turn_rad > 0; max_step_length_m > 0 by FootstepLimits.
        steps = max(
            abs(self.dyaw) / (limits.max_turn_rad * _LIMIT_MARGIN),
            math.hypot(self.dx, self.dy) / (limits.max_step_length_m * _LIMIT_MARGIN),
            1.0,
        )
        self.dt = 1.0 / steps
        self.length = math.hypot(self.dx, self.dy) + abs(self.dyaw)

    def pose(self, t: float) -> tuple[float, float, float]:
        return self.x0 + t * self.dx, self.y0 + t * self.dy, self.yaw0 + t * self.dyaw


class _Curve(_Segment):
    """Cubic Hermite curve between two poses, tangents along their headings."""

    def __init__(
        self, start: Pose2D, end: Pose2D, tangent_scale: float, limits: FootstepLimits
    ) -> None:
        p0 = np.array([start.x, start.y])
        p1 = np.array([end.x, end.y])
        tangent = tangent_scale * float(np.linalg.norm(p1 - p0))
        m0 = tangent * np.array([math.cos(start.yaw), math.sin(start.yaw)])
        m1 = tangent * np.array([math.cos(end.yaw), math.sin(end.yaw)])
        u = np.linspace(0.0, 1.0, _CURVE_SAMPLES)[:, None]  # (n, 1)
        u2, u3 = u * u, u * u * u
        points = (
            (2 * u3 - 3 * u2 + 1) * p0
            + (u3 - 2 * u2 + u) * m0
            + (-2 * u3 + 3 * u2) * p1
            + (u3 - u2) * m1
        )  # (n, 2)
        velocity = (
            (6 * u2 - 6 * u) * p0
            + (3 * u2 - 4 * u + 1) * m0
            + (-6 * u2 + 6 * u) * p1
            + (3 * u2 - 2 * u) * m1
        )  # (n, 2)
        heading = np.unwrap(np.arctan2(velocity[:, 1], velocity[:, 0]))  # (n,)
        heading += start.yaw - heading[0]  # exact start yaw, same branch as the start pose
        arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))
        self.length = float(arc[-1])
        self._t = arc / self.length  # (n,) normalised arc length
        self._x, self._y, self._yaw = points[:, 0], points[:, 1], heading
        self._x[-1], self._y[-1] = end.x, end.y
        steps = math.ceil(self.length / limits.max_step_length_m - 1e-9)
        self.dt = 1.0 / max(steps, 1)

    def pose(self, t: float) -> tuple[float, float, float]:
        return (
            float(np.interp(t, self._t, self._x)),
            float(np.interp(t, self._t, self._y)),
            float(np.interp(t, self._t, self._yaw)),
        )


@dataclass(frozen=True)
class FreeSpaceFootsteps(FixedFootstepsMixin):
    """Footstep generator for an obstacle-free, flat floor; a ``FootstepPlanner``.

    Attributes:
        limits: Reach of one step; every planned step satisfies
            ``step_is_reachable(previous, foothold, limits)``.
        shuffle_radius_m: Goals closer than this in [m] are reached by one linearly
            interpolated segment (turn, side steps, steps back) instead of walking.
        close_radius_m: Goals closer than this in [m] that are turned by more than
            ``close_turn_rad`` are reached by turn, walk, turn rather than a curve.
        close_turn_rad: See ``close_radius_m``, in [rad].
        max_curve_bearing_rad: Largest angle in [rad] between the start heading and the
            direction to the goal for a curve; beyond it the robot first turns on the spot.
        max_curve_arrival_rad: Largest angle in [rad] between the direction to the goal and
            the goal yaw for a curve; beyond it the robot turns on the spot at the goal.
        tangent_scale: Hermite tangent length as a multiple of the start-goal distance.
        stop_tol_m: The robot "stands at the goal" (empty plan) when
            ``goal_reached(stance, swing, goal)`` and its feet are parallel, side by side at
            nominal width, within this tolerance in [m] ...
        stop_tol_rad: ... and this one in [rad].
    """

    limits: FootstepLimits = field(default_factory=FootstepLimits)
    shuffle_radius_m: float = 0.3
    close_radius_m: float = 0.5
    close_turn_rad: float = 0.5
    max_curve_bearing_rad: float = math.radians(60.0)
    max_curve_arrival_rad: float = math.radians(90.0)
    tangent_scale: float = 1.0
    stop_tol_m: float = 0.02
    stop_tol_rad: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.limits, FootstepLimits):
            raise PlanningError(
                f"FreeSpaceFootsteps.limits must be a FootstepLimits, got {self.limits!r}"
            )
        for name in (
            "shuffle_radius_m",
            "close_radius_m",
            "close_turn_rad",
            "max_curve_bearing_rad",
            "max_curve_arrival_rad",
            "tangent_scale",
            "stop_tol_m",
            "stop_tol_rad",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
                raise PlanningError(
                    f"FreeSpaceFootsteps.{name} must be finite and >= 0, got {value!r}"
                )
        if self.tangent_scale <= 0.0:
            raise PlanningError(
                f"FreeSpaceFootsteps.tangent_scale must be > 0, got {self.tangent_scale!r}"
            )
        if self.limits.max_turn_rad <= 0.0:
            raise PlanningError(
                "FreeSpaceFootsteps needs limits.max_turn_rad > 0 rad to turn, got "
                f"{self.limits.max_turn_rad!r}"
            )

    # ----------------------------------------------------------------------------------
    # FootstepPlanner

    def plan(self, stance: Foothold, swing: Foothold, goal: Pose2D, max_steps: int) -> FootstepPlan:
        """Footholds that walk the midpoint from the current feet to ``goal``.

        Args:
            stance: The foot on the ground during the next step, world frame.
            swing: The foot that moves next, world frame; only its side is used (and, for
                the "already at the goal" test, its pose).
            goal: Goal pose of the midpoint between the feet, world frame [m, m, rad].
            max_steps: Most footholds to return, >= 0.

        Returns:
            Footholds at the stance's z with the nominal swing (``swing`` None). Ends with the feet
            parallel at nominal width about ``goal`` (reason "goal"), or after
            ``max_steps`` footholds (reason "horizon"). Empty with reached_goal True when
            the robot already stands at the goal (see ``stop_tol_m``).

        Raises:
            PlanningError: Both feet are the same foot, or max_steps is negative.
        """
        if stance.foot == swing.foot:
            raise PlanningError(
                f"stance and swing are both the {stance.foot} foot; the swing foot must be "
                f"the other one ({other_foot(stance.foot)})"
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
            raise PlanningError(f"max_steps must be an integer >= 0, got {max_steps!r}")
        if self.stands_at(stance, swing, goal):
            return FootstepPlan((), True, "goal", 0)

        path = self.midpoint_path(stance, swing.foot, goal)
        footholds: list[Foothold] = []
        previous = stance
        index, t = 0, 0.0  # path point of ``previous``
        previous_at_end = not path  # the stance foot already stands at the goal
        # past the horizon the path is walked on without keeping the footholds: the plan's
        # steps_to_goal (cheap, a few microseconds a step)
        steps = 0
        while steps < max(max_steps, COUNTED_STEPS):
            if path and t >= 1.0 and index < len(path) - 1:
                index, t = index + 1, 0.0
            foot = other_foot(previous.foot)
            if previous_at_end:
                foothold = foothold_at(goal, foot, self.limits.nominal_width_m, stance.z)
                steps += 1
                if steps <= max_steps:
                    footholds.append(foothold)
                    return FootstepPlan(tuple(footholds), True, "goal", steps)
                return FootstepPlan(tuple(footholds), False, "horizon", steps)
            t, foothold = self._advance(path[index], t, previous, foot, stance.z)
            steps += 1
            if steps <= max_steps:
                footholds.append(foothold)
            previous = foothold
            previous_at_end = index == len(path) - 1 and t >= 1.0
        return FootstepPlan(tuple(footholds), False, "horizon")

    # ----------------------------------------------------------------------------------
    # Parts, public for tests and for planners that build on this one.

    def stands_at(self, stance: Foothold, swing: Foothold, goal: Pose2D) -> bool:
        """Whether the feet are within ``goal_reached`` tolerance of ``goal`` and parallel
        beside each other at nominal width (within ``stop_tol_m`` / ``stop_tol_rad``)."""
        if not goal_reached(stance, swing, goal):
            return False
        forward, left, dyaw = step_in_stance_frame(stance, swing)
        side = 1.0 if swing.foot == "left" else -1.0
        return (
            abs(forward) <= self.stop_tol_m
            and abs(side * left - self.limits.nominal_width_m) <= self.stop_tol_m
            and abs(dyaw) <= self.stop_tol_rad
        )

    def closed_stance(self, stance: Foothold, swing_foot: str) -> Pose2D:
        """The midpoint if the ``swing_foot`` stood parallel beside ``stance`` at nominal
        width, world frame [m, m, rad]: where the midpoint path starts."""
        side = 1.0 if swing_foot == "left" else -1.0
        half = 0.5 * side * self.limits.nominal_width_m
        return Pose2D(
            stance.x - half * math.sin(stance.yaw),
            stance.y + half * math.cos(stance.yaw),
            stance.yaw,
        )

    def midpoint_path(self, stance: Foothold, swing_foot: str, goal: Pose2D) -> list[_Segment]:
        """The segments of the midpoint path from the closed stance to ``goal`` (see the
        module docstring); empty when the closed stance is the goal."""
        start = self.closed_stance(stance, swing_foot)
        dx, dy = goal.x - start.x, goal.y - start.y
        distance = math.hypot(dx, dy)
        turn = wrap_angle(goal.yaw - start.yaw)
        if distance <= self.shuffle_radius_m:
            segments: list[_Segment] = [_Blend(start, goal, self.limits)]
        else:
            bearing = math.atan2(dy, dx)
            curve_ok = (
                abs(wrap_angle(bearing - start.yaw)) <= self.max_curve_bearing_rad
                and abs(wrap_angle(goal.yaw - bearing)) <= self.max_curve_arrival_rad
                and (distance >= self.close_radius_m or abs(turn) <= self.close_turn_rad)
            )
            if curve_ok:
                # Same yaw branch as the start so the curve turns the short way round.
                end = Pose2D(goal.x, goal.y, start.yaw + turn)
                segments = [_Curve(start, end, self.tangent_scale, self.limits)]
            else:
                facing = start.yaw + wrap_angle(bearing - start.yaw)
                turned = Pose2D(start.x, start.y, facing)
                arrived = Pose2D(goal.x, goal.y, facing)
                segments = [
                    _Blend(start, turned, self.limits),
                    _Curve(turned, arrived, self.tangent_scale, self.limits),
                    _Blend(arrived, goal, self.limits),
                ]
        return [s for s in segments if s.length > _NEGLIGIBLE]

    def _advance(
        self, segment: _Segment, t: float, stance: Foothold, foot: str, z: float
    ) -> tuple[float, Foothold]:
        """The next foothold of ``foot`` on ``segment`` after the stance foot's point ``t``:
        the nominal advance, or cut back by bisection until reachable."""
        width = self.limits.nominal_width_m

        def place(tau: float) -> Foothold:
            return foothold_at(Pose2D(*segment.pose(tau)), foot, width, z)

        target = t + segment.dt
        if target > 1.0 - _END_SNAP:  # land exactly on the segment's end
            target = 1.0
        foothold = place(target)
        if step_is_reachable(stance, foothold, self.limits)[0]:
            return target, foothold
        lo, hi = t, target
        for _ in range(_BISECTION_ITERATIONS):
            mid = 0.5 * (lo + hi)
            if step_is_reachable(stance, place(mid), self.limits)[0]:
                lo = mid
            else:
                hi = mid
        return lo, place(lo)


__all__ = ["FreeSpaceFootsteps"]
