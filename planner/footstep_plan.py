"""Footstep plans: the interface between footstep planners and the walking controller.

A footstep planner turns the robot's current feet and a goal pose into a sequence of
footholds (Hildebrandt et al. 2016, Sec. II; notes ``methods.md`` Sec. 4). It is called
before every step with the current feet, so only ``footholds[0]`` is certain to be
executed. The free-space generator (:mod:`planner.footstep_generator`), the explicit list of
a scene file (:mod:`planner.explicit_footsteps`) and the A* planner among obstacles
(:mod:`planner.astar_footsteps`) all implement :class:`FootstepPlanner`.

Frames: every pose is a foot's *sole frame* in the world: origin on the sole, x along the
foot's heading, y to the foot's left, z up. A step is judged in the sole frame of the stance
foot (the foot that stays on the ground while the other one swings), see
:func:`step_is_reachable`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

from planner.exceptions import PlanningError
from planner.swing_parameters import SwingParameters
from scenes import FEET, Obstacle, Pose2D

# Slack on the limits in step_is_reachable, in [m] and [rad], so that a step planned exactly
# on a limit is not rejected for rounding.
REACH_TOLERANCE = 1e-9


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to [-pi, pi) in [rad]."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def other_foot(foot: str) -> str:
    """The other foot: "right" for "left" and vice versa.

    Raises:
        PlanningError: ``foot`` is not one of :data:`scenes.FEET`.
    """
    if foot == "left":
        return "right"
    if foot == "right":
        return "left"
    raise PlanningError(f"unknown foot {foot!r}; valid feet: {', '.join(FEET)}")


@dataclass(frozen=True)
class Foothold:
    """Where one foot is placed.

    Attributes:
        foot: "left" or "right": the foot placed here.
        x: Sole frame origin along world x in [m].
        y: Sole frame origin along world y in [m].
        z: Sole frame origin along world z (height of the floor under the foot) in [m].
        yaw: Heading of the sole frame about world z in [rad], 0 along +x.
        swing: The swing parameters (dz, dy; H is set by the planning unit) of the step that
            lands here, as the footstep planner chose them (raised over an obstacle, or a
            scene footstep's ``clearance``); None for the nominal swing
            (:data:`planner.swing_parameters.NOMINAL_SWING`).

    :attr:`step_over` (the swing that lands here passes over an obstacle: the A* planner
    raised it, or a scene footstep asks for a raised clearance; the recording highlights
    such footholds) follows from ``swing``, so the two cannot disagree.
    """

    foot: str
    x: float
    y: float
    z: float
    yaw: float
    swing: SwingParameters | None = None

    def __post_init__(self) -> None:
        if self.foot not in FEET:
            raise PlanningError(
                f"Foothold.foot must be one of {', '.join(FEET)}, got {self.foot!r}"
            )
        for name in ("x", "y", "z", "yaw"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise PlanningError(f"Foothold.{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise PlanningError(f"Foothold.{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.swing is not None and not isinstance(self.swing, SwingParameters):
            raise PlanningError(
                f"Foothold.swing must be None or a SwingParameters, got {self.swing!r}"
            )

    @property
    def step_over(self) -> bool:
        """The swing that lands here is raised above the nominal one: a step over an
        obstacle (:attr:`planner.swing_parameters.SwingParameters.raised`)."""
        return self.swing is not None and self.swing.raised

    @property
    def pose(self) -> Pose2D:
        """The horizontal part (x [m], y [m], yaw [rad])."""
        return Pose2D(self.x, self.y, self.yaw)


@dataclass(frozen=True)
class FootstepPlan:
    """The result of :meth:`FootstepPlanner.plan`.

    Attributes:
        footholds: The planned footholds; ``footholds[0]`` is the next swing target (the
            current swing foot), then the feet alternate. Empty when the robot already
            stands at the goal (or when ``max_steps`` is 0).
        reached_goal: The plan ends in the goal stance.
        reason: Why the plan ends: "goal" (at the goal), "horizon" (``max_steps`` footholds
            were planned before the goal), "end_of_footsteps" (an explicit list ran out
            away from the goal); later planners may add e.g. "unreachable".
        steps_to_goal: The footholds from here to the goal stance, also those beyond the
            horizon that ``footholds`` leaves out, when the planner knows them (None: it
            does not, e.g. a partial plan); what `lola run`'s progress bar counts against.
    """

    footholds: tuple[Foothold, ...]
    reached_goal: bool
    reason: str
    steps_to_goal: int | None = None


@dataclass(frozen=True)
class SearchStats:
    """What a searching planner's last :meth:`FootstepPlanner.plan` did.

    Attributes:
        expansions: States expanded.
        generated: Valid children generated.
        cost: Path cost of the returned plan (before cutting to ``max_steps``).
        elapsed_s: Wall time [s].
        reason: The plan's reason.
        committed: The plan is the rest of the committed plan (the search ran out).
    """

    expansions: int
    generated: int
    cost: float
    elapsed_s: float
    reason: str
    committed: bool = False


class FootstepPlanner(Protocol):
    """Anything that plans footholds from the current feet to a goal.

    Every capability the episode and the replanning use is named here, so that no caller
    probes for it; a planner without it implements it as a no-op
    (:class:`FixedFootstepsMixin`). The swing parameters of a step travel on its foothold
    (:attr:`Foothold.swing`, :attr:`Foothold.step_over`).

    Attributes:
        supports_exclusions: :meth:`exclude` changes later plans (the episode's replans
            ask for alternatives only then).
    """

    supports_exclusions: bool

    def plan(self, stance: Foothold, swing: Foothold, goal: Pose2D, max_steps: int) -> FootstepPlan:
        """Plan up to ``max_steps`` footholds.

        Args:
            stance: The foot that stays on the ground during the next step, world frame.
            swing: The current pose of the foot that moves next, world frame.
            goal: Goal pose of the point midway between the feet (x [m], y [m], yaw [rad]).
            max_steps: Most footholds to return, >= 0.
        """
        ...

    @property
    def last_stats(self) -> SearchStats | None:
        """The search behind the last plan (None: the planner does not search)."""
        ...

    @property
    def replan_search_s(self) -> float:
        """Most wall time one replanning search takes [s] (0: no search, or one bounded by
        a count of expansions only)."""
        ...

    @property
    def standing_search_s(self) -> float:
        """Most wall time of a search made while the robot stands, the first plan's own
        limit [s] (0: no search, or one bounded by a count of expansions only)."""
        ...

    def update_obstacles(self, obstacles: Iterable[Obstacle]) -> None:
        """Plan with these obstacles (world frame, e.g. moving ones where they are now)."""
        ...

    def exclude(self, item: Foothold | tuple[Foothold, Foothold]) -> None:
        """Avoid a foothold, or a transition ``(stance, foothold)``, in later plans until
        :meth:`clear_exclusions`."""
        ...

    def clear_exclusions(self) -> None:
        """Forget everything :meth:`exclude` added."""
        ...

    def forget_plan(self) -> None:
        """Drop a committed plan: the next plan starts afresh."""
        ...

    def step_taken(self) -> None:
        """The step to the last plan's ``footholds[0]`` was executed."""
        ...


class FixedFootstepsMixin:
    """The :class:`FootstepPlanner` capabilities of a planner that neither searches nor
    sees obstacles (the free-space generator, a scene's explicit list): all no-ops."""

    supports_exclusions = False

    @property
    def last_stats(self) -> SearchStats | None:
        """None: no search."""
        return None

    @property
    def replan_search_s(self) -> float:
        """0: no search."""
        return 0.0

    @property
    def standing_search_s(self) -> float:
        """0: no search."""
        return 0.0

    def update_obstacles(self, obstacles: Iterable[Obstacle]) -> None:
        """Nothing: the plans do not depend on obstacles."""

    def exclude(self, item: Foothold | tuple[Foothold, Foothold]) -> None:
        """Nothing: there are no alternatives (``supports_exclusions`` is False)."""

    def clear_exclusions(self) -> None:
        """Nothing to forget."""

    def forget_plan(self) -> None:
        """Nothing: no plan is committed."""

    def step_taken(self) -> None:
        """Nothing: the plans start from the current feet."""


@dataclass(frozen=True)
class FootstepLimits:
    """Kinematic reach of one step, in the stance foot's sole frame.

    Attributes:
        max_step_length_m: Longest forward distance from the stance foothold to the next
            foothold along the stance foot's heading in [m] (the paper's Delta l), > 0.
        max_backward_m: Longest backward distance in [m], >= 0.
        nominal_width_m: Lateral distance between the two sole frames when standing in [m].
        min_width_m: Smallest lateral distance in [m]: the left foot stays at least this
            far left of the right foot (measured in the stance frame), > 0.
        max_width_m: Largest lateral distance in [m], >= nominal_width_m.
        max_turn_rad: Largest relative yaw of the new foothold w.r.t. the stance foot,
            turning outward (away from the stance foot), in [rad], >= 0.
        max_inward_turn_rad: Largest relative yaw turning inward in [rad], >= 0.
    """

    max_step_length_m: float = 0.30
    max_backward_m: float = 0.10
    nominal_width_m: float = 0.19
    min_width_m: float = 0.15
    max_width_m: float = 0.35
    max_turn_rad: float = 0.35
    max_inward_turn_rad: float = 0.10

    def __post_init__(self) -> None:
        names = (
            "max_step_length_m",
            "max_backward_m",
            "nominal_width_m",
            "min_width_m",
            "max_width_m",
            "max_turn_rad",
            "max_inward_turn_rad",
        )
        for name in names:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise PlanningError(f"FootstepLimits.{name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0.0:
                raise PlanningError(f"FootstepLimits.{name} must be finite and >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.max_step_length_m <= 0.0:
            raise PlanningError(
                f"FootstepLimits.max_step_length_m must be > 0 m, got {self.max_step_length_m!r}"
            )
        if self.min_width_m <= 0.0:
            raise PlanningError(
                "FootstepLimits.min_width_m must be > 0 m so that the feet cannot cross, "
                f"got {self.min_width_m!r}"
            )
        if not self.min_width_m <= self.nominal_width_m <= self.max_width_m:
            raise PlanningError(
                "FootstepLimits needs min_width_m <= nominal_width_m <= max_width_m, got "
                f"{self.min_width_m!r} <= {self.nominal_width_m!r} <= {self.max_width_m!r}"
            )


def step_in_stance_frame(stance: Foothold, foothold: Foothold) -> tuple[float, float, float]:
    """The new foothold relative to the stance sole frame.

    Returns:
        (forward [m], left [m], relative yaw wrapped to [-pi, pi) [rad]) of ``foothold`` in
        the sole frame of ``stance``.
    """
    dx, dy = foothold.x - stance.x, foothold.y - stance.y
    c, s = math.cos(stance.yaw), math.sin(stance.yaw)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(foothold.yaw - stance.yaw)


def step_is_reachable(
    stance: Foothold, foothold: Foothold, limits: FootstepLimits
) -> tuple[bool, str]:
    """Whether the swing foot can step to ``foothold`` while ``stance`` stays on the ground.

    The foothold is expressed in the stance sole frame (:func:`step_in_stance_frame`) and
    checked against ``limits``, each with a slack of :data:`REACH_TOLERANCE`:

    * forward in [-max_backward_m, max_step_length_m];
    * lateral: a left foothold must lie in [min_width_m, max_width_m] to the left of a right
      stance foot, a right foothold as far to the right of a left one (so feet never cross);
    * relative yaw: outward (away from the stance foot: positive for a left foothold,
      negative for a right one) at most max_turn_rad, inward at most max_inward_turn_rad.

    Returns:
        (True, "ok"), or (False, a sentence naming the violated limit and the values).
    """
    if foothold.foot == stance.foot:
        return False, f"same foot: the {stance.foot} foot cannot step while it is the stance"
    forward, left, dyaw = step_in_stance_frame(stance, foothold)
    side = 1.0 if foothold.foot == "left" else -1.0  # +1: the foothold belongs left
    lateral = side * left
    outward = side * dyaw
    tol = REACH_TOLERANCE
    if forward > limits.max_step_length_m + tol:
        return False, (
            f"too long: {forward:.4f} m forward > max_step_length_m {limits.max_step_length_m:g} m"
        )
    if forward < -limits.max_backward_m - tol:
        return False, (
            f"too far back: {-forward:.4f} m backward > max_backward_m {limits.max_backward_m:g} m"
        )
    if lateral < limits.min_width_m - tol:
        what = "crosses the stance foot" if lateral < 0.0 else "too narrow"
        return False, (
            f"{what}: the {foothold.foot} foothold is {lateral:.4f} m to the "
            f"{'left' if side > 0 else 'right'} of the stance < min_width_m "
            f"{limits.min_width_m:g} m"
        )
    if lateral > limits.max_width_m + tol:
        return False, f"too wide: {lateral:.4f} m > max_width_m {limits.max_width_m:g} m"
    if outward > limits.max_turn_rad + tol:
        return False, (
            f"over-turned outward: {outward:.4f} rad > max_turn_rad {limits.max_turn_rad:g} rad"
        )
    if outward < -limits.max_inward_turn_rad - tol:
        return False, (
            f"over-turned inward: {-outward:.4f} rad > max_inward_turn_rad "
            f"{limits.max_inward_turn_rad:g} rad"
        )
    return True, "ok"


def foothold_at(midpoint: Pose2D, foot: str, width_m: float, z: float = 0.0) -> Foothold:
    """The foothold of ``foot`` in a parallel stance about ``midpoint``.

    Args:
        midpoint: Pose of the point midway between the feet, world frame [m, m, rad].
        foot: "left" or "right".
        width_m: Lateral distance between the two sole frames in [m].
        z: Floor height in [m].

    Returns:
        The foothold ``width_m / 2`` to the ``foot`` side of ``midpoint``, with its yaw.
    """
    side = 1.0 if foot == "left" else -1.0
    half = 0.5 * side * width_m
    return Foothold(
        foot=foot,
        x=midpoint.x - half * math.sin(midpoint.yaw),
        y=midpoint.y + half * math.cos(midpoint.yaw),
        z=z,
        yaw=wrap_angle(midpoint.yaw),
    )


def stance_midpoint(a: Foothold, b: Foothold) -> Pose2D:
    """The point midway between two footholds: mean position [m] and mean yaw [rad].

    The yaw is the circular mean ``atan2(sin a + sin b, cos a + cos b)``, so 3.1 and -3.1
    average to pi, not 0; for opposite yaws (undefined mean) it is 0.
    """
    yaw = math.atan2(math.sin(a.yaw) + math.sin(b.yaw), math.cos(a.yaw) + math.cos(b.yaw))
    return Pose2D(0.5 * (a.x + b.x), 0.5 * (a.y + b.y), yaw)


def goal_reached(
    a: Foothold, b: Foothold, goal: Pose2D, tol_m: float = 0.15, tol_rad: float = 0.2
) -> bool:
    """Whether the midpoint of two feet is within ``tol_m`` [m] and ``tol_rad`` [rad] of
    ``goal`` (horizontal distance and wrapped yaw difference)."""
    mid = stance_midpoint(a, b)
    distance = math.hypot(mid.x - goal.x, mid.y - goal.y)
    return distance <= tol_m and abs(wrap_angle(mid.yaw - goal.yaw)) <= tol_rad


__all__ = [
    "REACH_TOLERANCE",
    "FixedFootstepsMixin",
    "Foothold",
    "FootstepLimits",
    "FootstepPlan",
    "FootstepPlanner",
    "SearchStats",
    "foothold_at",
    "goal_reached",
    "other_foot",
    "stance_midpoint",
    "step_in_stance_frame",
    "step_is_reachable",
    "wrap_angle",
]
