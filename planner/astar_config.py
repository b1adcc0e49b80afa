"""Configuration of the A* footstep planner (:mod:`planner.astar_footsteps`): its action
set, costs, search limits and commitment tolerances, and the goal tolerances of a plan."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.exceptions import PlanningError
from planner.step_over import MAX_DYNAMIC_STEP_OVER_LENGTH_M

GOAL_TOL_M = 0.15  # goal_reached's default position tolerance [m]
GOAL_TOL_RAD = 0.2  # goal_reached's default yaw tolerance [rad]
# A plan's closing step puts the goal within 0.1 m and 0.12 rad (the episode accepts
# 0.15 m, 0.2 rad): a plan that closes on the acceptance's edge leaves the landed robot
# outside it (about 2 cm and 0.05 rad off its plan). Half of the acceptance made the first
# plans to far goals run out of expansions.
PLAN_GOAL_TOL_M = 0.1
PLAN_GOAL_TOL_RAD = 0.12
GEODESIC_CELL_M = 0.05  # raster of the grid heuristic [m]


@dataclass(frozen=True)
class AStarConfig:
    """Action set, costs and limits of :class:`AStarFootsteps`.

    Attributes:
        forward_m: Forward step lengths of the normal actions [m] (stance frame).
        width_offsets_m: Lateral offsets from the nominal width [m].
        turns_rad: Relative yaws, outward positive [rad].
        step_over_forward_m: Longer forward lengths allowed only over an obstacle [m]
            (nominal width, no turn); None: from ``limits.max_step_length_m`` + 0.05 m in
            0.05 m steps up to ``max_step_over_length_m``.
        max_step_over_length_m: Longest step-over step [m] (kinematic, see
            :mod:`planner.step_over`).
        step_cost: Constant cost per step.
        comfort_step_m: Forward length [m] beyond which ``long_step_weight`` applies.
        long_step_weight: Cost per m of forward length beyond ``comfort_step_m``.
        backward_weight: Cost per m of backward step.
        width_weight: Cost per m of lateral offset from the nominal width.
        turn_weight: Cost per rad of relative yaw.
        step_over_cost: Extra cost of a step over an obstacle.
        step_over_length_weight: Extra cost per m of a step-over step beyond
            ``limits.max_step_length_m`` (so the shortest sufficient step is taken).
        goal_offset_weight: Cost per m between the closed stance's midpoint and the goal,
            added to the closing step (prefers the exact goal stance).
        step_over_height_weight: Cost per m of dz above the nominal clearance.
        clearance_weight: Cost of a foothold touching the clearance distance field's zero.
        clearance_distance_m: Clearance [m] beyond which a foothold costs nothing extra.
        swing_samples: Points of the swing path checked for collisions.
        key_resolution_m: Closed-set grid in x, y [m].
        key_resolution_rad: Closed-set grid in yaw [rad].
        heuristic_weight: Weight of the heuristic in the search order (weighted A*): 1 gives
            optimal plans, larger values plans at most that factor more costly, found with
            far fewer expansions; 0 is Dijkstra's search.
        stop_at_horizon: End the search at the first expanded state ``max_steps`` steps
            deep (reason "horizon"; it is replanned before every step anyway) instead of
            searching on to the goal and cutting the plan.
        grid_heuristic: Use the 2-D geodesic distance around tall obstacles (a coarse
            raster, :meth:`~planner.foothold_validity.ObstacleMap.geodesic`) instead of the
            straight distance where it is longer. It guides the search around walls; it is
            a close under-estimate but not a strict bound (the midpoint may pass closer to
            an obstacle than a foot centre), so the cost test uses False.
        max_expansions: Most expanded states per plan.
        first_plan_expansions: Most expanded states of the first plan (see
            ``first_plan_time_s``).
        max_time_s: Most wall time per plan [s] (ignored when ``deterministic``).
        first_plan_time_s: Most wall time of the first plan, while the robot still stands
            (or after :meth:`AStarFootsteps.forget_plan`) [s].
        deterministic: Only the expansion limit applies: same input, same plan anywhere.
        unreachable_expansions: Expansions for the best partial plan towards a goal that the
            connectivity test shows unreachable.
        search_padding_m: Search area: the box around feet, goal and obstacles grown by this
            [m]; states outside are not expanded.
        exclusion_tol_m: An excluded foothold or transition covers poses within this [m] ...
        exclusion_tol_rad: ... and this [rad].
        commit_tol_m: The committed plan continues from a stance foot within this [m] of
            one of its footholds ...
        commit_tol_rad: ... and this [rad] (see :meth:`AStarFootsteps.plan`).
        committed_search_expansions: While the committed plan still holds and has at most
            ``committed_search_steps`` steps left, the search from the current feet gets at
            most this many expansions: a plan to the goal found within them replaces it,
            else the committed rest is the plan (0: no search while it holds).
        committed_search_steps: See ``committed_search_expansions``; farther from the goal
            a 200-expansion search does not reach it, and the committed plan is kept
            without one.
    """

    forward_m: tuple[float, ...] = (-0.1, 0.0, 0.1, 0.2, 0.3)
    width_offsets_m: tuple[float, ...] = (-0.04, 0.0, 0.06, 0.14)
    turns_rad: tuple[float, ...] = (-0.1, 0.0, 0.15, 0.3)
    step_over_forward_m: tuple[float, ...] | None = None
    max_step_over_length_m: float = MAX_DYNAMIC_STEP_OVER_LENGTH_M
    step_cost: float = 1.0
    comfort_step_m: float = 0.2
    long_step_weight: float = 1.0
    backward_weight: float = 2.0
    width_weight: float = 4.0
    turn_weight: float = 1.0
    heading_weight: float = 2.0
    goal_blend_m: float = 0.5
    nominal_actions: bool = True
    step_over_cost: float = 0.3
    step_over_length_weight: float = 3.0
    goal_offset_weight: float = 2.0
    step_over_height_weight: float = 2.0
    clearance_weight: float = 0.3
    clearance_distance_m: float = 0.25
    swing_samples: int = 8
    key_resolution_m: float = 0.05
    key_resolution_rad: float = math.radians(15.0)
    heuristic_weight: float = 3.0
    stop_at_horizon: bool = False
    grid_heuristic: bool = True
    max_expansions: int = 1500
    first_plan_expansions: int = 6000
    max_time_s: float = 0.3
    first_plan_time_s: float = 10.0
    deterministic: bool = False
    unreachable_expansions: int = 200
    search_padding_m: float = 1.0
    exclusion_tol_m: float = 0.03
    exclusion_tol_rad: float = 0.1
    commit_tol_m: float = 0.05
    commit_tol_rad: float = 0.15
    committed_search_expansions: int = 200
    committed_search_steps: int = 6

    def __post_init__(self) -> None:
        for name in ("forward_m", "width_offsets_m", "turns_rad"):
            values = getattr(self, name)
            if not values or not all(math.isfinite(v) for v in values):
                raise PlanningError(f"AStarConfig.{name} must be finite numbers, got {values!r}")
        for name in (
            "max_step_over_length_m",
            "step_cost",
            "key_resolution_m",
            "key_resolution_rad",
            "clearance_distance_m",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise PlanningError(f"AStarConfig.{name} must be finite and > 0, got {value!r}")
        for name in (
            "comfort_step_m",
            "long_step_weight",
            "backward_weight",
            "width_weight",
            "turn_weight",
            "heading_weight",
            "goal_blend_m",
            "step_over_cost",
            "step_over_length_weight",
            "goal_offset_weight",
            "step_over_height_weight",
            "clearance_weight",
            "heuristic_weight",
            "max_time_s",
            "search_padding_m",
            "exclusion_tol_m",
            "exclusion_tol_rad",
            "first_plan_time_s",
            "commit_tol_m",
            "commit_tol_rad",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise PlanningError(f"AStarConfig.{name} must be finite and >= 0, got {value!r}")
        for name in (
            "swing_samples",
            "max_expansions",
            "first_plan_expansions",
            "unreachable_expansions",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise PlanningError(f"AStarConfig.{name} must be an integer >= 1, got {value!r}")
        for name in ("committed_search_expansions", "committed_search_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise PlanningError(f"AStarConfig.{name} must be an integer >= 0, got {value!r}")


__all__ = [
    "GEODESIC_CELL_M",
    "GOAL_TOL_M",
    "GOAL_TOL_RAD",
    "PLAN_GOAL_TOL_M",
    "PLAN_GOAL_TOL_RAD",
    "AStarConfig",
]
