"""A* footstep planner among obstacles (Hildebrandt et al. 2016, Sec. II-C(b); ref. [19]).

:class:`AStarFootsteps` is a :class:`~planner.footstep_plan.FootstepPlanner` that can replace
the free-space generator: it is called before every step with the current (planned) feet and
searches discrete footsteps to the goal stance.

Search:

* State: the pose (x, y, yaw; z = 0, flat floor) of the foot that was placed last, i.e. the
  stance foot of the next step, and which foot it is. The closed set uses a discretised key
  (``key_resolution_m`` / ``key_resolution_rad``, default 5 cm / 15 deg): the first path to
  reach a cell wins. The swing foot's lift-off for the next step is the state's parent.
  (A 2 cm / 5 deg grid makes the plateaus in front of obstacles, where many nearly equal
  footstep sequences have the same cost estimate, so large that a plan needs thousands of
  expansions; 5 cm / 15 deg keeps it to tens or hundreds.)
* Actions, in the stance foot's sole frame (mirrored for a right foothold): forward
  ``forward_m`` x lateral ``nominal_width + width_offsets_m`` x rotation ``turns_rad``
  (outward positive), all inside :class:`~planner.footstep_plan.FootstepLimits`; longer steps
  ``step_over_forward_m`` (up to :data:`planner.step_over.MAX_STEP_OVER_LENGTH_M`) that are
  only allowed as steps over an obstacle; and, near the goal, a step to the exact goal
  foothold. The feet alternate.
* A child is valid when its sole lies on free floor, keeps ``FOOT_GAP_M`` from the stance
  sole (and its nominal swing ``SWING_FOOT_GAP_M``), and the swept foot and lower leg of the
  nominal swing (lift-off -> touch-down, dz = 0.03 m, dy = 0) miss every obstacle
  (:class:`planner.foothold_validity.ObstacleMap`). When only low, shallow obstacles are hit,
  the swing is raised over them (:func:`planner.step_over.design_step_over`): the foothold
  then carries its dz and sagittal offset dy as :attr:`~planner.footstep_plan.Foothold.swing`
  and is a ``step_over`` (:mod:`planner.astar_swing`).
* Cost of a step: ``step_cost`` + ``long_step_weight`` per m beyond ``comfort_step_m`` +
  ``backward_weight`` per m back + ``width_weight`` per m off the nominal width +
  ``turn_weight`` per rad + (step over) ``step_over_cost`` + ``step_over_height_weight`` per
  m of dz above nominal + ``step_over_length_weight`` per m beyond the normal step length +
  (closing step) ``goal_offset_weight`` per m of goal offset + ``clearance_weight`` *
  max(0, 1 - d / ``clearance_distance_m``) with d the distance-field clearance of the sole
  centre.
* Heuristic (admissible and consistent): ``step_cost + c_min * max(0, |m - goal| - 0.15 m)
  + turn_weight * max(0, |yaw - goal yaw| - 0.2 rad)`` (the closing step is still to come),
  where m is the midpoint the feet would have if the swing foot closed beside the stance
  foot, and ``c_min`` the smallest ratio of (step cost without turn, clearance and height
  terms) to the advance of that midpoint over every reachable step (evaluated on a dense
  grid once per configuration). With ``grid_heuristic`` the distance is at least the 2-D
  geodesic around tall obstacles; ``heuristic_weight`` > 1 (default 3) trades optimality
  for speed (weighted A*).
* Goal: a step that closes the feet (parallel at nominal width beside the stance foot) with
  ``goal_reached`` true within ``PLAN_GOAL_TOL_M`` / ``PLAN_GOAL_TOL_RAD`` (0.1 m, 0.12 rad,
  inside the episode's 0.15 m, 0.2 rad so that landing errors do not leave the robot
  outside); the closing step is part of the plan, as in the free-space generator.
* Limits: ``max_expansions`` and ``max_time_s`` (the first plan ``first_plan_expansions``
  and ``first_plan_time_s``, a search after the committed plan stopped holding
  ``first_plan_expansions`` too; a search while it holds at most
  ``committed_search_expansions``); ``deterministic=True`` applies only the expansion
  limits. When they run out the plan is the path to the expanded state closest to
  the goal by the heuristic (reason "limit"). When the open set empties, or a conservative
  2-D connectivity test (:meth:`~planner.connectivity.WallConnectivity.connected`, over the
  search region grown by :data:`~planner.connectivity.REGION_MARGIN_M`: the search expands
  nothing outside it) shows that no foot can reach the goal, the reason is "unreachable" with
  the best partial plan (at
  most ``unreachable_expansions`` expansions; possibly empty: stay).

Plans longer than ``max_steps`` are cut (reason "horizon"), as the free-space generator does.

Commitment (replanning before every step without dithering): the search runs to the goal,
not to a fixed depth (a depth-limited weighted A* prefers short shuffles that postpone the
hard step, e.g. a step over, beyond its horizon at every replan). A plan that reaches the
goal is *committed*. Before every step the planner checks, from the current feet, whether
the rest of the committed plan still holds
(:func:`planner.astar_commitment.committed_remainder`: same goal,
the stance foot on one of its footholds, every remaining step valid with the current
obstacles and exclusions, the first from the real feet); if so it is the plan, except that
near the goal (at most ``committed_search_steps`` steps left) a short search
(``committed_search_expansions``) from the real feet may replace it with a plan to the goal
(the closing steps then start from where the feet really are). Otherwise (a new goal, a moved
obstacle, an excluded transition, the robot off the plan) it searches from the current
feet with the first plan's expansions (the time limit stays ``max_time_s``): a plan to the
goal is committed (unless it was asked with exclusions, a question for
one step); when the
search runs out of expansions or time, or finds no way on with its discrete actions, the
best partial plan is used. The first plan (the robot still standing) has
``first_plan_expansions`` and ``first_plan_time_s``.

Step-over steps may be longer than ``limits.max_step_length_m``: they satisfy
:func:`~planner.footstep_plan.step_is_reachable` with :attr:`AStarFootsteps.step_over_limits`
(the same limits with the kinematic step-over length). All other steps satisfy ``limits``.

The parts: the configuration (:mod:`planner.astar_config`), the commitment policy and
exclusions (:mod:`planner.astar_commitment`), one search (:mod:`planner.astar_search`), the
swing geometry (:mod:`planner.astar_swing`); this module holds the planner, its action set,
costs and heuristic.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from planner.astar_commitment import (
    CommittedPlan,
    Exclusion,
    as_exclusion,
    committed_remainder,
    search_limits,
)
from planner.astar_config import (
    GEODESIC_CELL_M,
    GOAL_TOL_M,
    GOAL_TOL_RAD,
    PLAN_GOAL_TOL_M,
    PLAN_GOAL_TOL_RAD,
    AStarConfig,
)
from planner.astar_cost_kernel import pack_weights
from planner.astar_search import Node, Search, Step, search_region
from planner.astar_swing import SwingSamples, step_foothold
from planner.exceptions import PlanningError
from planner.foothold_validity import GEODESIC_STRETCH, ObstacleMap
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import (
    Foothold,
    FootstepLimits,
    FootstepPlan,
    SearchStats,
    other_foot,
    step_is_reachable,
)
from planner.kernel_warm_up import warm_kernels
from scenes import Obstacle, Pose2D

CACHE_SIZE = 20000  # expansions kept for the next plans


@dataclass
class AStarFootsteps:
    """A* footstep planner among obstacles; a ``FootstepPlanner`` (module docstring).

    Args:
        scene_obstacles: The obstacles (world frame); :meth:`update_obstacles` replaces them.
        limits: Reach of a normal step.
        config: Actions, costs and limits of the search.

    The swing of a step over an obstacle rides on its foothold (``swing`` with dz and dy,
    ``step_over`` True); other footholds have the nominal swing (``swing`` None).

    Attributes:
        last_stats: :class:`SearchStats` of the last plan, None before the first.
        step_over_limits: ``limits`` with the longest step-over step as
            ``max_step_length_m``: the reach that step-over steps satisfy.
        actions: (n, 4) action set: forward [m], lateral [m], outward turn [rad], 1 for a
            step allowed only over an obstacle; ``actions_far`` without those (used where
            no obstacle is near).
        swing_samples: The unit swing at the checked samples (:class:`SwingSamples`).
        supports_exclusions: True (:meth:`exclude` changes later plans).
    """

    supports_exclusions = True

    scene_obstacles: tuple[Obstacle, ...] | list[Obstacle] = ()
    limits: FootstepLimits = field(default_factory=FootstepLimits)
    config: AStarConfig = field(default_factory=AStarConfig)
    #: The wall clock of the time limits [s] (injected by tests that slow it down).
    clock: Callable[[], float] = field(default=time.perf_counter, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.limits, FootstepLimits):
            raise PlanningError(f"limits must be a FootstepLimits, got {self.limits!r}")
        if not isinstance(self.config, AStarConfig):
            raise PlanningError(f"config must be an AStarConfig, got {self.config!r}")
        self.scene_obstacles = tuple(self.scene_obstacles)
        self.last_stats: SearchStats | None = None
        self._excluded: list[Exclusion] = []
        self._committed: CommittedPlan | None = None
        self._planned = False  # has planned since construction or forget_plan()
        self._map_cache: tuple[tuple, ObstacleMap] | None = None
        self._cache: tuple[tuple, dict] | None = None
        self._free_space = FreeSpaceFootsteps(self.limits)
        self._build_actions()
        self.swing_samples = SwingSamples.at(self.config.swing_samples)
        warm_kernels(AStarFootsteps)  # compiled before any search's clock runs

    # ----------------------------------------------------------------------------------
    # Setup

    def _build_actions(self) -> None:
        cfg, lim = self.config, self.limits
        rows = []
        for f in cfg.forward_m:
            for dw in cfg.width_offsets_m:
                for turn in cfg.turns_rad:
                    rows.append((f, lim.nominal_width_m + dw, turn, 0.0))
        if cfg.step_over_forward_m is None:
            longest = cfg.max_step_over_length_m
            over = np.arange(lim.max_step_length_m + 0.025, longest + 1e-9, 0.025).tolist()
        else:
            over = list(cfg.step_over_forward_m)
        for f in over:
            rows.append((f, lim.nominal_width_m, 0.0, 1.0))
        actions = np.array(rows, dtype=float).reshape(-1, 4)
        self.step_over_limits = replace(
            lim, max_step_length_m=max([lim.max_step_length_m] + [float(f) for f in over])
        )
        # Every action must be reachable (step-over ones with the step-over length).
        stance = Foothold("right", 0.0, 0.0, 0.0, 0.0)
        for f, w, turn, is_over in actions:
            foothold = Foothold("left", f, w, 0.0, turn)
            reach = self.step_over_limits if is_over else lim
            ok, why = step_is_reachable(stance, foothold, reach)
            if not ok:
                raise PlanningError(
                    f"action (forward {f:g} m, width {w:g} m, turn {turn:g} rad) is outside "
                    f"the limits: {why}"
                )
        self.actions = actions  # (n, 4): forward, lateral, outward turn, step-over only
        self.actions_far = actions[actions[:, 3] == 0.0]  # no obstacle to step over near
        self._c_min = self._heuristic_rate()

    def base_cost(self, forward, lateral, turn) -> np.ndarray:
        """Step cost without the turn, clearance and step-over-height terms."""
        cfg = self.config
        forward = np.asarray(forward, dtype=float)
        cost = cfg.step_cost + cfg.long_step_weight * np.maximum(forward - cfg.comfort_step_m, 0.0)
        cost = cost + cfg.backward_weight * np.maximum(-forward, 0.0)
        cost = cost + cfg.width_weight * np.abs(np.asarray(lateral) - self.limits.nominal_width_m)
        beyond = forward - self.limits.max_step_length_m
        over = np.where(
            beyond > 1e-9, cfg.step_over_cost + cfg.step_over_length_weight * beyond, 0.0
        )
        return cost + over + 0.0 * np.asarray(turn)

    def cost_weights(self, goal: Pose2D, side: float) -> np.ndarray:
        """The costs' and heuristics' constants for :func:`planner.astar_cost_kernel.child_costs`
        of steps of the foot on ``side`` (+1 left, -1 right) toward ``goal``."""
        cfg, lim = self.config, self.limits
        return pack_weights(
            step_cost=cfg.step_cost, comfort_step_m=cfg.comfort_step_m,
            long_step_weight=cfg.long_step_weight, backward_weight=cfg.backward_weight,
            width_weight=cfg.width_weight, nominal_width_m=lim.nominal_width_m,
            max_step_length_m=lim.max_step_length_m, step_over_cost=cfg.step_over_cost,
            step_over_length_weight=cfg.step_over_length_weight, turn_weight=cfg.turn_weight,
            clearance_weight=cfg.clearance_weight, clearance_distance_m=cfg.clearance_distance_m,
            heading_weight=cfg.heading_weight, goal_blend_m=cfg.goal_blend_m,
            heuristic_rate=self._c_min, side=side, goal_x=goal.x, goal_y=goal.y,
            goal_yaw=goal.yaw, grid_heuristic=float(cfg.grid_heuristic),
            geodesic_stretch=GEODESIC_STRETCH, geodesic_cell_m=GEODESIC_CELL_M,
            goal_tol_m=GOAL_TOL_M, goal_tol_rad=GOAL_TOL_RAD,
        )  # fmt: skip

    def _heuristic_rate(self) -> float:
        """Smallest base cost per m of closed-stance midpoint advance over all steps."""
        lim = self.limits
        f = np.linspace(-lim.max_backward_m, lim.max_step_length_m, 121)[:, None, None]
        w = np.linspace(lim.min_width_m, lim.max_width_m, 41)[None, :, None]
        t = np.linspace(-lim.max_inward_turn_rad, lim.max_turn_rad, 41)[None, None, :]
        half = 0.5 * self.limits.nominal_width_m
        advance = np.hypot(f + half * np.sin(t), w - half * np.cos(t) - half)
        cost = self.base_cost(f, w, t)
        ratio = np.where(advance > 1e-9, cost / np.maximum(advance, 1e-9), np.inf)
        # The step-over actions (nominal width, no turn), each exactly.
        over = self.actions[self.actions[:, 3] > 0.0]
        over_advance = np.hypot(over[:, 0], over[:, 1] - 2.0 * half)
        over_ratio = self.base_cost(over[:, 0], over[:, 1], over[:, 2]) / over_advance
        # A grid minimum, lowered by 2 % so that it also bounds the steps between samples.
        return 0.98 * float(min(ratio.min(), over_ratio.min(initial=np.inf)))

    def obstacle_map(self, region: tuple[float, float, float, float]) -> ObstacleMap:
        """The ObstacleMap for the current obstacles covering ``region``, cached."""
        if self._map_cache is not None:
            key, cached = self._map_cache
            if key[0] is self.scene_obstacles:
                x0, y0 = cached.origin
                x1 = x0 + cached.shape_cells[0] * cached.cell_m
                y1 = y0 + cached.shape_cells[1] * cached.cell_m
                if region[0] >= x0 and region[1] >= y0 and region[2] <= x1 and region[3] <= y1:
                    return cached
        grown = (region[0] - 2.0, region[1] - 2.0, region[2] + 2.0, region[3] + 2.0)
        built = ObstacleMap(self.scene_obstacles, region=grown)
        self._map_cache = ((self.scene_obstacles,), built)
        return built

    def expansion_cache(self, obstacle_map: ObstacleMap, goal: Pose2D) -> dict:
        """Expansions (children before the search area and exclusions) for this map and
        goal, kept from plan to plan: replanning from a foothold of the last plan finds
        most of its states already expanded."""
        key = (goal.x, goal.y, goal.yaw)
        if (
            self._cache is None
            or self._cache[0][0] is not obstacle_map
            or self._cache[0][1] != key
            or len(self._cache[1]) > CACHE_SIZE
        ):
            self._cache = ((obstacle_map, key), {})
        return self._cache[1]

    # ----------------------------------------------------------------------------------
    # Public interface

    def update_obstacles(self, obstacles: Iterable[Obstacle]) -> None:
        """Replace the obstacles (e.g. new positions of moving ones) for the next plans.

        The committed plan is kept: it is checked against the new obstacles before it is
        used again."""
        self.scene_obstacles = tuple(obstacles)
        self._map_cache = None
        self._cache = None

    @property
    def replan_search_s(self) -> float:
        """Most wall time one replanning search takes [s]: ``max_time_s``, 0 when
        ``deterministic`` (bounded by expansions only)."""
        return 0.0 if self.config.deterministic else self.config.max_time_s

    @property
    def standing_search_s(self) -> float:
        """Most wall time of a search made while the robot stands (the first plan, and
        the first after a stop) [s]: ``first_plan_time_s``, 0 when ``deterministic``."""
        return 0.0 if self.config.deterministic else self.config.first_plan_time_s

    def step_taken(self) -> None:
        """Nothing: every plan starts from the current feet (the committed plan is found
        again from them)."""

    def forget_plan(self) -> None:
        """Drop the committed plan (the next plan searches with the first plan's limits)."""
        self._committed = None
        self._planned = False

    def exclude(self, item: Foothold | tuple[Foothold, Foothold]) -> None:
        """Make later plans avoid a foothold, or a transition ``(stance, foothold)``.

        A foothold excludes every pose of that foot within ``exclusion_tol_m`` /
        ``exclusion_tol_rad`` of it; a transition excludes such footholds only as the step
        from a stance foot within the same tolerance of ``stance``. Kept until
        :meth:`clear_exclusions`.
        """
        self._excluded.append(as_exclusion(item))

    def clear_exclusions(self) -> None:
        """Forget everything :meth:`exclude` added."""
        self._excluded.clear()

    def plan(
        self,
        stance: Foothold,
        swing: Foothold,
        goal: Pose2D,
        max_steps: int,
        excluded: Iterable[Foothold | tuple[Foothold, Foothold]] = (),
        time_limit_s: float | None = None,
    ) -> FootstepPlan:
        """Plan footholds from the current feet to the goal stance (module docstring).

        Args:
            stance: The foot on the ground during the next step, world frame.
            swing: The foot that moves next (its pose is the first step's lift-off).
            goal: Goal pose of the midpoint between the feet, world frame [m, m, rad].
            max_steps: Most footholds to return, >= 0.
            excluded: Extra footholds or ``(stance, foothold)`` transitions to avoid in this
                plan only (see :meth:`exclude`).
            time_limit_s: Most wall time of this search [s] when it is shorter than the
                configured one (the step's remaining budget); ignored when ``deterministic``.
                A search that runs out of it ends with reason "limit" (its best partial plan,
                or the committed plan while that holds).

        Returns:
            Footholds at z = stance.z; step-over steps carry ``swing`` and ``step_over``. Reasons:
            "goal", "horizon", "limit", "unreachable".

        Raises:
            PlanningError: Both feet are the same foot, or max_steps is negative.
        """
        t0 = self.clock()
        if stance.foot == swing.foot:
            raise PlanningError(
                f"stance and swing are both the {stance.foot} foot; the swing foot must be "
                f"the other one ({other_foot(stance.foot)})"
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
            raise PlanningError(f"max_steps must be an integer >= 0, got {max_steps!r}")
        if self._free_space.stands_at(stance, swing, goal):
            self.last_stats = SearchStats(0, 0, 0.0, self.clock() - t0, "goal")
            return FootstepPlan((), True, "goal", 0)
        exclusions = self._excluded + [as_exclusion(item) for item in excluded]
        first = not self._planned
        self._planned = True
        search = Search(self, stance, swing, goal, exclusions, t0, max_steps=max_steps, first=first)
        if time_limit_s is not None:
            search.time_limit_s = min(search.time_limit_s, time_limit_s)
        kept = None
        if self._committed is not None:
            kept = committed_remainder(
                self._committed, goal, stance, swing, self.config, search.transition_valid
            )
            rest = None if kept is None else kept[0]
            search.expansion_cap, search.expansion_budget = search_limits(rest, self.config)
        committed = kept is not None
        if committed and search.expansion_cap == 0:
            steps, cost = kept
            reason = "goal"
        else:
            steps, reason, cost = self._searched(search, stance, swing, goal, exclusions)
            committed = committed and reason != "goal"
            if committed:
                steps, cost = kept
                reason = "goal"
        reached = reason == "goal"
        to_goal = len(steps) if reached else None
        if reason == "horizon" or (reached and len(steps) > max_steps):
            reached, reason = False, "horizon"
        footholds = tuple(f for f, _, _ in steps[:max_steps])
        elapsed = self.clock() - t0
        self.last_stats = SearchStats(
            search.expansions, search.generated, cost, elapsed, reason, committed
        )
        return FootstepPlan(footholds, reached, reason, to_goal)

    def _searched(self, search: Search, stance, swing, goal, exclusions) -> tuple:
        """Run the search: (steps (foothold, dz, dy), reason, cost); a plan to the goal
        asked without exclusions becomes the committed plan (a plan asked with exclusions
        is a question for one step, which the caller may not take)."""
        nodes, end, reason = search.run()
        path: list[Node] = []
        i = end
        while i > 0:
            path.append(nodes[i])
            i = nodes[i].parent
        path.reverse()
        z = stance.z
        steps = [(step_foothold(n.foot, n.x, n.y, z, n.yaw, n.dz, n.dy), n.dz, n.dy) for n in path]
        if reason == "goal" and not exclusions:
            g = tuple(n.g for n in path)
            self._committed = CommittedPlan(goal, stance, swing, tuple(steps), g)
        return steps, reason, nodes[end].g

    # ----------------------------------------------------------------------------------
    # Graph, public for tests

    def heuristic(self, state: Foothold, goal: Pose2D, obstacle_map=None) -> float:
        """Estimate of the cost from ``state`` (the last placed foot) to the goal: the
        module docstring's formula; with an ``obstacle_map`` (``grid_heuristic``) the
        midpoint distance is at least the 2-D geodesic around obstacles."""
        return float(
            self.heuristics(
                np.array([state.x]),
                np.array([state.y]),
                np.array([state.yaw]),
                state.foot,
                goal,
                obstacle_map,
            )[0]
        )

    def heuristic_at(self, x: float, y: float, yaw: float, foot: str, goal: Pose2D, hmap) -> float:
        """:meth:`heuristic` of the state (x, y, yaw, foot): the arithmetic of
        :meth:`heuristics` on floats."""
        side = -1.0 if foot == "left" else 1.0
        half = 0.5 * side * self.limits.nominal_width_m
        mx = x - half * math.sin(yaw)
        my = y + half * math.cos(yaw)
        d = float(np.hypot(mx - goal.x, my - goal.y))
        if hmap is not None:
            geo = hmap.geodesic_at_point((goal.x, goal.y), mx, my, GEODESIC_CELL_M)
            geo = geo / 1.0824 - 2.0 * GEODESIC_CELL_M if math.isfinite(geo) else d
            d = max(d, geo)
        turn = abs((yaw - goal.yaw + math.pi) % (2.0 * math.pi) - math.pi)
        return (
            self.config.step_cost
            + self._c_min * max(0.0, d - GOAL_TOL_M)
            + self.config.turn_weight * max(0.0, turn - GOAL_TOL_RAD)
        )

    def heuristics(self, x, y, yaw, foot: str, goal: Pose2D, obstacle_map=None) -> np.ndarray:
        """:meth:`heuristic` for many states of ``foot`` at (x, y, yaw) (k,)."""
        side = -1.0 if foot == "left" else 1.0
        half = 0.5 * side * self.limits.nominal_width_m
        mx = x - half * np.sin(yaw)
        my = y + half * np.cos(yaw)
        d = np.hypot(mx - goal.x, my - goal.y)
        geo = None
        if obstacle_map is not None:
            geo = obstacle_map.geodesic_at((goal.x, goal.y), mx, my, GEODESIC_CELL_M)
        return self.heuristics_mid(yaw, d, geo, goal)

    def heuristics_mid(self, yaw, d, geo, goal: Pose2D) -> np.ndarray:
        """:meth:`heuristics` from the yaws, the midpoints' straight distances ``d`` to the
        goal and their geodesic distances ``geo`` (None without the grid heuristic)."""
        if geo is not None:
            # 8-connected paths are up to 8.2 % long; two cells of slack for the raster.
            geo = np.where(np.isfinite(geo), geo / 1.0824 - 2.0 * GEODESIC_CELL_M, d)
            d = np.maximum(d, geo)
        turn = np.abs((yaw - goal.yaw + math.pi) % (2.0 * math.pi) - math.pi)
        return (
            self.config.step_cost
            + self._c_min * np.maximum(0.0, d - GOAL_TOL_M)
            + self.config.turn_weight * np.maximum(0.0, turn - GOAL_TOL_RAD)
        )

    def successors(self, stance: Foothold, lift_off: Foothold, goal: Pose2D) -> list[Step]:
        """The valid steps from ``stance`` with the swing foot at ``lift_off`` (no search
        area or exclusions)."""
        pad = self.config.search_padding_m
        region = search_region([stance, lift_off], goal, self.scene_obstacles, pad)
        search = Search(self, stance, lift_off, goal, [], self.clock(), region=region)
        return search.children(stance.x, stance.y, stance.yaw, stance.foot, lift_off)


__all__ = [
    "GOAL_TOL_M",
    "GOAL_TOL_RAD",
    "PLAN_GOAL_TOL_M",
    "PLAN_GOAL_TOL_RAD",
    "AStarConfig",
    "AStarFootsteps",
    "SearchStats",
    "Step",
]
