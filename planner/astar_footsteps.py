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
  the swing is raised over them (:func:`planner.step_over.design_step_over`): the step then
  carries ``clearance_m = dz`` and a sagittal offset dy (:attr:`AStarFootsteps.swing_params`).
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
  2-D connectivity test (:meth:`~planner.foothold_validity.ObstacleMap.connected`) shows that
  no foot can reach the goal, the reason is "unreachable" with the best partial plan (at
  most ``unreachable_expansions`` expansions; possibly empty: stay).

Plans longer than ``max_steps`` are cut (reason "horizon"), as the free-space generator does.

Commitment (replanning before every step without dithering): the search runs to the goal,
not to a fixed depth (a depth-limited weighted A* prefers short shuffles that postpone the
hard step, e.g. a step over, beyond its horizon at every replan). A plan that reaches the
goal is *committed*. Before every step the planner checks, from the current feet, whether
the rest of the committed plan still holds (:meth:`_Search.committed_remainder`: same goal,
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
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from planner.exceptions import PlanningError
from planner.foothold_validity import (
    FOOT_GAP_M,
    SOLE_CENTRE_FORWARD_M,
    SWING_FOOT_GAP_M,
    ObstacleMap,
    _soles_apart,
    sole_centres,
    soles_apart,
)
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import (
    DEFAULT_CLEARANCE_M,
    Foothold,
    FootstepLimits,
    FootstepPlan,
    foothold_at,
    goal_reached,
    other_foot,
    stance_midpoint,
    step_in_stance_frame,
    step_is_reachable,
    wrap_angle,
)
from planner.step_over import (
    MAX_DYNAMIC_STEP_OVER_LENGTH_M,
    design_step_over_batch,
    swing_samples,
)
from scenes import Obstacle, Pose2D

GOAL_TOL_M = 0.15  # goal_reached's default position tolerance [m]
GOAL_TOL_RAD = 0.2  # goal_reached's default yaw tolerance [rad]
# A plan's closing step puts the goal within 0.1 m and 0.12 rad (the episode accepts
# 0.15 m, 0.2 rad): a plan that closes on the acceptance's edge leaves the landed robot
# outside it (about 2 cm and 0.05 rad off its plan). Half of the acceptance made the first
# plans to far goals run out of expansions.
PLAN_GOAL_TOL_M = 0.1
PLAN_GOAL_TOL_RAD = 0.12
_SNAP_RADIUS_M = 1.0  # try the exact goal foothold within this midpoint distance [m]
_SIDE_BY_SIDE_TOL = 1e-6  # a closing step: (0, nominal width, 0) within this [m, rad]
_GEODESIC_CELL_M = 0.05  # raster of the grid heuristic [m]
_CACHE_SIZE = 20000  # expansions kept for the next plans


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


@dataclass(frozen=True)
class SearchStats:
    """What the last :meth:`AStarFootsteps.plan` did.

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


@dataclass(slots=True)
class _Node:
    x: float
    y: float
    yaw: float
    foot: str
    parent: int  # -1 for the root; the root's lift-off is the given swing foot
    g: float
    dz: float
    dy: float
    goal: bool
    depth: int


@dataclass(frozen=True)
class Step:
    """A successor of a search state (public for tests and tools).

    Attributes:
        foothold: The new foothold (with ``clearance_m`` set for a step over).
        cost: Cost of the step.
        dz_m: Swing clearance dz [m].
        dy_m: Swing sagittal offset dy [m].
        closes_at_goal: The step closes the feet at the goal.
    """

    foothold: Foothold
    cost: float
    dz_m: float
    dy_m: float
    closes_at_goal: bool


@dataclass
class AStarFootsteps:
    """A* footstep planner among obstacles; a ``FootstepPlanner`` (module docstring).

    Args:
        scene_obstacles: The obstacles (world frame); :meth:`update_obstacles` replaces them.
        limits: Reach of a normal step.
        config: Actions, costs and limits of the search.

    Attributes:
        swing_params: ``{index: (dz [m], dy [m])}`` for every foothold of the last plan:
            dz is also its ``clearance_m`` (or the nominal 0.03 m), dy the sagittal offset of
            the middle swing control point (0 unless stepping over).
        last_stats: :class:`SearchStats` of the last plan, None before the first.
        step_over_limits: ``limits`` with the longest step-over step as
            ``max_step_length_m``: the reach that step-over steps satisfy.
    """

    scene_obstacles: tuple[Obstacle, ...] | list[Obstacle] = ()
    limits: FootstepLimits = field(default_factory=FootstepLimits)
    config: AStarConfig = field(default_factory=AStarConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.limits, FootstepLimits):
            raise PlanningError(f"limits must be a FootstepLimits, got {self.limits!r}")
        if not isinstance(self.config, AStarConfig):
            raise PlanningError(f"config must be an AStarConfig, got {self.config!r}")
        self.scene_obstacles = tuple(self.scene_obstacles)
        self.swing_params: dict[int, tuple[float, float]] = {}
        self.last_stats: SearchStats | None = None
        self._excluded: list[tuple[Foothold | None, Foothold]] = []
        self._committed: _Committed | None = None
        self._planned = False  # has planned since construction or forget_plan()
        self._map_cache: tuple[tuple, ObstacleMap] | None = None
        self._cache: tuple[tuple, dict] | None = None
        self._free_space = FreeSpaceFootsteps(self.limits)
        self._build_actions()
        self._line, self._vertical, self._sagittal = swing_samples(self.config.swing_samples)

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
        self._actions = actions  # (n, 4): forward, lateral, outward turn, step-over only
        self._actions_far = actions[actions[:, 3] == 0.0]  # no obstacle to step over near
        self._c_min = self._heuristic_rate()

    def _base_cost(self, forward, lateral, turn) -> np.ndarray:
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

    def _heuristic_rate(self) -> float:
        """Smallest base cost per m of closed-stance midpoint advance over all steps."""
        lim = self.step_over_limits
        f = np.linspace(-lim.max_backward_m, lim.max_step_length_m, 121)[:, None, None]
        w = np.linspace(lim.min_width_m, lim.max_width_m, 41)[None, :, None]
        t = np.linspace(-lim.max_inward_turn_rad, lim.max_turn_rad, 41)[None, None, :]
        half = 0.5 * self.limits.nominal_width_m
        advance = np.hypot(f + half * np.sin(t), w - half * np.cos(t) - half)
        cost = self._base_cost(f, w, t)
        ratio = np.where(advance > 1e-9, cost / np.maximum(advance, 1e-9), np.inf)
        # A grid minimum, lowered by 2 % so that it also bounds the steps between samples.
        return 0.98 * float(ratio.min())

    def _obstacle_map(self, region: tuple[float, float, float, float]) -> ObstacleMap:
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

    def _expansion_cache(self, obstacle_map: ObstacleMap, goal: Pose2D) -> dict:
        """Expansions (children before the search area and exclusions) for this map and
        goal, kept from plan to plan: replanning from a foothold of the last plan finds
        most of its states already expanded."""
        key = (goal.x, goal.y, goal.yaw)
        if (
            self._cache is None
            or self._cache[0][0] is not obstacle_map
            or self._cache[0][1] != key
            or len(self._cache[1]) > _CACHE_SIZE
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
        self._excluded.append(_exclusion(item))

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
    ) -> FootstepPlan:
        """Plan footholds from the current feet to the goal stance (module docstring).

        Args:
            stance: The foot on the ground during the next step, world frame.
            swing: The foot that moves next (its pose is the first step's lift-off).
            goal: Goal pose of the midpoint between the feet, world frame [m, m, rad].
            max_steps: Most footholds to return, >= 0.
            excluded: Extra footholds or ``(stance, foothold)`` transitions to avoid in this
                plan only (see :meth:`exclude`).

        Returns:
            Footholds at z = stance.z; step-over steps carry ``clearance_m``. Reasons:
            "goal", "horizon", "limit", "unreachable".

        Raises:
            PlanningError: Both feet are the same foot, or max_steps is negative.
        """
        t0 = time.perf_counter()
        if stance.foot == swing.foot:
            raise PlanningError(
                f"stance and swing are both the {stance.foot} foot; the swing foot must be "
                f"the other one ({other_foot(stance.foot)})"
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 0:
            raise PlanningError(f"max_steps must be an integer >= 0, got {max_steps!r}")
        self.swing_params = {}
        if self._free_space.stands_at(stance, swing, goal):
            self.last_stats = SearchStats(0, 0, 0.0, time.perf_counter() - t0, "goal")
            return FootstepPlan((), True, "goal")
        exclusions = self._excluded + [_exclusion(item) for item in excluded]
        first = not self._planned
        self._planned = True
        search = _Search(
            self, stance, swing, goal, exclusions, t0, max_steps=max_steps, first=first
        )
        kept = None
        if self._committed is not None:
            kept = search.committed_remainder(self._committed, stance, swing)
            if kept is not None:
                # the committed rest holds: near the goal (where a few expansions reach it)
                # a short search may still find a better plan from the real feet
                near = len(kept) <= self.config.committed_search_steps
                search.expansion_cap = self.config.committed_search_expansions if near else 0
            else:
                # it no longer holds: a plan from scratch, with the first plan's expansions
                # (the time limit stays the replanning one)
                search.expansion_budget = self.config.first_plan_expansions
        if kept is not None and search.expansion_cap == 0:
            steps, reason, cost = kept, "goal", search.kept_committed
        else:
            nodes, end, reason = search.run()
            path: list[_Node] = []
            i = end
            while i > 0:
                path.append(nodes[i])
                i = nodes[i].parent
            path.reverse()
            z = stance.z
            steps = [
                (Foothold(n.foot, n.x, n.y, z, n.yaw, _clearance(n.dz, n.dy)), n.dz, n.dy)
                for n in path
            ]
            cost = nodes[end].g
            if reason == "goal":
                search.kept_committed = None
                if not exclusions:
                    # (a plan asked with exclusions is a question for one step, which the
                    # caller may not take: it does not replace the committed plan)
                    self._committed = _Committed(
                        goal, stance, swing, tuple(steps), tuple(n.g for n in path)
                    )
            elif kept is not None:
                steps, reason, cost = kept, "goal", search.kept_committed
            else:
                search.kept_committed = None
        footholds = [f for f, _, _ in steps]
        self.swing_params = {k: (dz, dy) for k, (_, dz, dy) in enumerate(steps)}
        reached = reason == "goal"
        if reason == "horizon" or (reached and len(footholds) > max_steps):
            reached, reason = False, "horizon"
        footholds = footholds[:max_steps]
        self.swing_params = {k: v for k, v in self.swing_params.items() if k < max_steps}
        self.last_stats = SearchStats(
            search.expansions,
            search.generated,
            cost,
            time.perf_counter() - t0,
            reason,
            search.kept_committed is not None,
        )
        return FootstepPlan(tuple(footholds), reached, reason)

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

    def _heuristic_at(self, x: float, y: float, yaw: float, foot: str, goal: Pose2D, hmap) -> float:
        """:meth:`heuristic` of the state (x, y, yaw, foot): the arithmetic of
        :meth:`heuristics` on floats."""
        side = -1.0 if foot == "left" else 1.0
        half = 0.5 * side * self.limits.nominal_width_m
        mx = x - half * math.sin(yaw)
        my = y + half * math.cos(yaw)
        d = float(np.hypot(mx - goal.x, my - goal.y))
        if hmap is not None:
            geo = hmap._geodesic_at((goal.x, goal.y), mx, my, _GEODESIC_CELL_M)
            geo = geo / 1.0824 - 2.0 * _GEODESIC_CELL_M if math.isfinite(geo) else d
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
            geo = obstacle_map.geodesic_at((goal.x, goal.y), mx, my, _GEODESIC_CELL_M)
        return self._heuristics_mid(yaw, d, geo, goal)

    def _heuristics_mid(self, yaw, d, geo, goal: Pose2D) -> np.ndarray:
        """:meth:`heuristics` from the yaws, the midpoints' straight distances ``d`` to the
        goal and their geodesic distances ``geo`` (None without the grid heuristic)."""
        if geo is not None:
            # 8-connected paths are up to 8.2 % long; two cells of slack for the raster.
            geo = np.where(np.isfinite(geo), geo / 1.0824 - 2.0 * _GEODESIC_CELL_M, d)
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
        region = _region([stance, lift_off], goal, self.scene_obstacles, self.config)
        search = _Search(self, stance, lift_off, goal, [], time.perf_counter(), region=region)
        return search.children(stance.x, stance.y, stance.yaw, stance.foot, lift_off)


@dataclass(frozen=True)
class _Committed:
    """The last plan that reached the goal: from ``stance``, the steps (foothold, dz, dy)."""

    goal: Pose2D
    stance: Foothold
    swing: Foothold  # the first step's lift-off
    steps: tuple[tuple[Foothold, float, float], ...]
    g: tuple[float, ...]  # path cost up to and including each step


def _clearance(dz: float, dy: float) -> float | None:
    """A foothold's ``clearance_m``: dz for a raised (step-over) swing, else None."""
    return dz if dz > DEFAULT_CLEARANCE_M + 1e-9 or dy != 0.0 else None


def _same_pose(a: Foothold, b: Foothold, tol_m: float, tol_rad: float) -> bool:
    return (
        a.foot == b.foot
        and math.hypot(a.x - b.x, a.y - b.y) <= tol_m
        and abs(wrap_angle(a.yaw - b.yaw)) <= tol_rad
    )


def _exclusion(item) -> tuple[Foothold | None, Foothold]:
    if isinstance(item, Foothold):
        return None, item
    try:
        stance, foothold = item
    except (TypeError, ValueError) as err:
        raise PlanningError(
            f"an exclusion is a Foothold or a (stance, foothold) pair of Footholds, got {item!r}"
        ) from err
    if not (isinstance(stance, Foothold) and isinstance(foothold, Foothold)):
        raise PlanningError(
            f"an exclusion is a Foothold or a (stance, foothold) pair of Footholds, got {item!r}"
        )
    return stance, foothold


def _region(feet, goal: Pose2D, obstacles, config: AStarConfig) -> tuple[float, ...]:
    xs = [f.x for f in feet] + [goal.x]
    ys = [f.y for f in feet] + [goal.y]
    for o in obstacles:
        xs.append(o.pos[0])
        ys.append(o.pos[1])
    pad = config.search_padding_m
    return (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)


class _Search:
    """One A* search (state of :meth:`AStarFootsteps.plan`)."""

    def __init__(
        self,
        planner: AStarFootsteps,
        stance: Foothold,
        swing: Foothold,
        goal: Pose2D,
        exclusions,
        t0: float,
        region=None,
        max_steps: int | None = None,
        first: bool = False,
    ) -> None:
        self.max_steps = max_steps
        self.first = first
        cfg = planner.config
        self.time_limit_s = cfg.first_plan_time_s if first else cfg.max_time_s
        self.kept_committed: float | None = None  # cost of the kept committed remainder
        self.expansion_cap: int | None = None  # fewer expansions (a committed plan holds)
        self.expansion_budget: int | None = None  # other expansions (it no longer holds)
        self.p = planner
        self.cfg = planner.config
        self.goal = goal
        self.stance = stance
        self.swing = swing
        self.exclusions = exclusions
        self.t0 = t0
        self.region = region or _region([stance, swing], goal, planner.scene_obstacles, self.cfg)
        self.map = planner._obstacle_map(self.region)
        self.cache = planner._expansion_cache(self.map, goal)
        self.expansions = 0
        self.generated = 0

    # Candidate generation ------------------------------------------------------------

    def children(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> list[Step]:
        """The valid steps from the stance (x, y, yaw, foot) with the swing foot at ``lift``."""
        out = self.expand(x, y, yaw, foot, lift)
        new_foot = other_foot(foot)
        steps = []
        for cx, cy, cyaw, cost, dz, dy, closes in zip(*out, strict=True):
            over = dz > DEFAULT_CLEARANCE_M + 1e-9 or dy != 0.0
            foothold = Foothold(new_foot, cx, cy, 0.0, wrap_angle(cyaw), dz if over else None)
            steps.append(Step(foothold, float(cost), float(dz), float(dy), bool(closes)))
        return steps

    def reference_headings(self, mx: np.ndarray, my: np.ndarray) -> np.ndarray:
        """Path heading [rad] at midpoints (mx, my) (k,): the geodesic's direction
        (:meth:`~planner.foothold_validity.ObstacleMap.path_headings`), turned towards the
        goal yaw within ``goal_blend_m`` of the goal."""
        goal, cfg = self.goal, self.cfg
        ref = self.map.path_headings((goal.x, goal.y), mx, my, _GEODESIC_CELL_M)
        if cfg.goal_blend_m > 0.0:
            d = np.hypot(mx - goal.x, my - goal.y)
            blend = np.minimum(1.0, np.maximum(0.0, 1.0 - d / cfg.goal_blend_m))
            ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        return ref

    def _reference_heading_at(self, mx: float, my: float) -> float:
        """:meth:`reference_headings` at one midpoint (the same arithmetic on floats)."""
        goal, cfg = self.goal, self.cfg
        ref = self.map._path_heading_at((goal.x, goal.y), mx, my, _GEODESIC_CELL_M)
        if cfg.goal_blend_m > 0.0:
            d = float(np.hypot(mx - goal.x, my - goal.y))
            blend = min(1.0, max(0.0, 1.0 - d / cfg.goal_blend_m))
            ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        return ref

    def expand(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> tuple:
        """Valid children as arrays (x, y, yaw, cost, dz, dy, closes_at_goal), each (k,),
        inside the search area and not excluded."""
        return self._children_arrays(x, y, yaw, foot, lift)[:7]

    def _children_arrays(self, x, y, yaw, foot: str, lift) -> tuple:
        """:meth:`expand` and the children's heuristics (the 8th array, see
        :meth:`AStarFootsteps.heuristics`); cached per state and lift-off."""
        key = (foot, x, y, yaw, lift.x, lift.y, lift.yaw)
        out = self.cache.get(key)
        if out is None:
            out = self._expand(x, y, yaw, foot, lift)
            self.cache[key] = out
        cx, cy, cyaw = out[0], out[1], out[2]
        r = self.region
        keep = (cx >= r[0]) & (cx <= r[2]) & (cy >= r[1]) & (cy <= r[3])
        if self.exclusions:
            keep &= self._not_excluded(foot, x, y, yaw, other_foot(foot), cx, cy, cyaw)
        if keep.all():
            return out
        return tuple(v[keep] for v in out)

    def _nominal(self, x, y, yaw, c, s, side) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nominal steps (forward, left, turn) (k,) in the stance frame: the midpoint
        advances along the path heading, the new foot at nominal width turned to it; as long
        as the limits allow, and also the length that ends at the goal."""
        lim = self.p.limits
        half = 0.5 * side * lim.nominal_width_m
        m0x, m0y = x - half * s, y + half * c  # closed stance of the stance foot
        ref = self._reference_heading_at(m0x, m0y)
        shrink = 1.0 - 1e-6
        if side > 0:
            lo, hi = -lim.max_inward_turn_rad * shrink, lim.max_turn_rad * shrink
        else:
            lo, hi = -lim.max_turn_rad * shrink, lim.max_inward_turn_rad * shrink
        dpsi = min(max(wrap_angle(ref - yaw), lo), hi)
        phi = 0.5 * dpsi  # direction of the midpoint's advance in the stance frame
        # Stance frame: forward = a + b L, side * left = e + q L for an advance L [m].
        a, b = -half * math.sin(dpsi), math.cos(phi)
        e = 0.5 * lim.nominal_width_m * (1.0 + math.cos(dpsi))
        q = side * math.sin(phi)
        longest = (lim.max_step_length_m * shrink - a) / b
        if q > 1e-12:
            longest = min(longest, (lim.max_width_m * shrink - e) / q)
        elif q < -1e-12:
            longest = min(longest, (e - lim.min_width_m / shrink) / -q)
        if longest <= 1e-3 or e < lim.min_width_m:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        lengths = [longest]
        to_goal = math.hypot(self.goal.x - m0x, self.goal.y - m0y)
        if to_goal < longest - 1e-3:
            lengths.append(to_goal)
        length = np.array(lengths)
        return a + b * length, side * (e + q * length), np.full(len(length), dpsi)

    def _expand(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> tuple:
        p, cfg, lim = self.p, self.cfg, self.p.limits
        new_foot = other_foot(foot)
        side = 1.0 if new_foot == "left" else -1.0
        far = self.map._clearance_at(x, y) > cfg.max_step_over_length_m + 0.5
        acts = p._actions_far if far else p._actions
        fwd, lat, turn = acts[:, 0], side * acts[:, 1], side * acts[:, 2]
        only_over = acts[:, 3] > 0.0
        c, s = math.cos(yaw), math.sin(yaw)
        extra = []
        if cfg.nominal_actions:
            extra.append(self._nominal(x, y, yaw, c, s, side))
        # The exact goal foothold, near the goal.
        half = -0.5 * side * lim.nominal_width_m
        mid_x, mid_y = x - half * s, y + half * c
        if math.hypot(mid_x - self.goal.x, mid_y - self.goal.y) < _SNAP_RADIUS_M:
            target = foothold_at(self.goal, new_foot, lim.nominal_width_m)
            here = Foothold(foot, x, y, 0.0, yaw)
            if step_is_reachable(here, target, lim)[0]:
                f, l_, t_ = step_in_stance_frame(here, target)
                extra.append((np.array([f]), np.array([l_]), np.array([t_])))
        if extra:
            fwd = np.concatenate([fwd] + [v[0] for v in extra])
            lat = np.concatenate([lat] + [v[1] for v in extra])
            turn = np.concatenate([turn] + [v[2] for v in extra])
            only_over = np.concatenate([only_over, np.zeros(len(fwd) - len(only_over), bool)])
        cx = x + c * fwd - s * lat
        cy = y + s * fwd + c * lat
        cyaw = yaw + turn
        # Each check is per candidate, so the cheap ones run first and the exact ones only
        # on the candidates still left (the same result as testing all).
        cos_c, sin_c = np.cos(cyaw), np.sin(cyaw)
        scx = cx + SOLE_CENTRE_FORWARD_M * cos_c  # sole centres (sole_centres)
        scy = cy + SOLE_CENTRE_FORWARD_M * sin_c
        # the upper body (over the point between the stance foot and the new foothold) clear
        # of tall obstacles, the sole apart from the stance foot ...
        keep = self._upper_body_clear(x, y, cx, cy)
        keep &= _soles_apart(scx, scy, cyaw, (x, y, yaw), FOOT_GAP_M)
        idx = np.flatnonzero(keep)
        # ... and on free floor
        if len(idx):
            idx = idx[self.map._footholds_free(cx[idx], cy[idx], cyaw[idx], cos_c[idx], sin_c[idx])]
        # ... and apart from the stance foot on the way there (the nominal swing's samples,
        # also those of the obstacle test below)
        lx, ly, lyaw = lift.x, lift.y, lift.yaw
        line = p._line[None, :]
        n_line = p._line.size
        ex, ey = cx[idx] - lx, cy[idx] - ly
        dyaw = (cyaw[idx] - lyaw + math.pi) % (2.0 * math.pi) - math.pi
        sx = (lx + line * ex[:, None]).ravel()
        sy = (ly + line * ey[:, None]).ravel()
        syaw = (lyaw + line * dyaw[:, None]).ravel()
        cos_s, sin_s = np.cos(syaw), np.sin(syaw)
        if len(idx):
            apart = _soles_apart(
                sx + SOLE_CENTRE_FORWARD_M * cos_s,
                sy + SOLE_CENTRE_FORWARD_M * sin_s,
                syaw,
                (x, y, yaw),
                SWING_FOOT_GAP_M,
            )
            clear = apart.reshape(len(idx), -1).all(axis=1)
        else:
            clear = np.zeros(0, dtype=bool)
        idx = idx[clear]
        fwd, lat, turn, cx, cy, cyaw, only_over, scx, scy = (
            v[idx] for v in (fwd, lat, turn, cx, cy, cyaw, only_over, scx, scy)
        )
        k = len(idx)
        dz = np.full(k, DEFAULT_CLEARANCE_M)
        dy = np.zeros(k)
        if k == 0:
            return cx, cy, cyaw, np.zeros(0), dz, dy, np.zeros(0, dtype=bool), np.zeros(0)
        # Nominal swing from the lift-off to each foothold (dz nominal, dy = 0).
        ex, ey, dyaw = ex[clear], ey[clear], dyaw[clear]
        rows = np.repeat(clear, n_line)
        hits = self.map._swing_collisions(
            sx[rows],
            sy[rows],
            syaw[rows],
            np.tile(p._vertical * DEFAULT_CLEARANCE_M, k),
            cos_s[rows],
            sin_s[rows],
        )
        hits = hits.reshape(k, n_line, -1).any(axis=1)  # (k, n_shapes)
        hit_any = hits.any(axis=1)
        valid = ~(only_over & ~hit_any)  # longer steps only over an obstacle
        over_cost = np.zeros(k)
        if hit_any.any():
            j = np.flatnonzero(hit_any & valid)
            ok, dz_j, dy_j = self._step_over(lx, ly, ex[j], ey[j], hits[j])
            if ok.any():
                # The raised swing must clear everything (also what it now passes).
                jj = j[ok]
                again = self._swing_hits(
                    lx, ly, lyaw, ex[jj], ey[jj], dyaw[jj], dz_j[ok], dy_j[ok]
                ).any(axis=1)
                ok[np.flatnonzero(ok)[again]] = False
            valid[j[~ok]] = False
            dz[j[ok]], dy[j[ok]] = dz_j[ok], dy_j[ok]
            over_cost[j[ok]] = cfg.step_over_height_weight * (dz_j[ok] - DEFAULT_CLEARANCE_M)
            short = fwd[j[ok]] <= lim.max_step_length_m + 1e-9
            over_cost[j[ok][short]] += cfg.step_over_cost  # longer ones carry it in the base
        sel = np.flatnonzero(valid)
        fwd, lat, turn, cx, cy, cyaw, dz, dy, over_cost, scx, scy = (
            v[sel] for v in (fwd, lat, turn, cx, cy, cyaw, dz, dy, over_cost, scx, scy)
        )
        clearance = self.map.clearance(scx, scy)
        cost = p._base_cost(fwd, side * lat, turn) + cfg.turn_weight * np.abs(turn) + over_cost
        cost = cost + cfg.clearance_weight * np.maximum(
            0.0, 1.0 - clearance / cfg.clearance_distance_m
        )
        # The midpoints of the closed stances beside the new footholds: the reference
        # heading's and the heuristic's (AStarFootsteps.heuristics for new_foot), one
        # raster lookup for both.
        goal = self.goal
        hmap = self.map if cfg.grid_heuristic else None
        half_new = 0.5 * side * lim.nominal_width_m
        sin_f, cos_f = sin_c[idx][sel], cos_c[idx][sel]
        mx, my = cx + half_new * sin_f, cy - half_new * cos_f
        d_goal = np.hypot(mx - goal.x, my - goal.y)
        if cfg.heading_weight > 0.0:
            ref, geo = self.map._path_headings(
                (goal.x, goal.y), mx, my, _GEODESIC_CELL_M, hmap is not None
            )
            if cfg.goal_blend_m > 0.0:
                blend = np.minimum(1.0, np.maximum(0.0, 1.0 - d_goal / cfg.goal_blend_m))
                ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
            deviation = np.abs((cyaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
            cost = cost + cfg.heading_weight * deviation
        elif hmap is not None:
            geo = hmap.geodesic_at((goal.x, goal.y), mx, my, _GEODESIC_CELL_M)
        h_children = p._heuristics_mid(cyaw, d_goal, geo if hmap is not None else None, goal)
        closes = (
            (np.abs(fwd) < _SIDE_BY_SIDE_TOL)
            & (np.abs(side * lat - lim.nominal_width_m) < _SIDE_BY_SIDE_TOL)
            & (np.abs(turn) < _SIDE_BY_SIDE_TOL)
        )
        for i in np.flatnonzero(closes):
            here = Foothold(foot, x, y, 0.0, yaw)
            there = Foothold(new_foot, float(cx[i]), float(cy[i]), 0.0, wrap_angle(float(cyaw[i])))
            closes[i] = goal_reached(here, there, self.goal, PLAN_GOAL_TOL_M, PLAN_GOAL_TOL_RAD)
            if closes[i]:
                mid = stance_midpoint(here, there)
                offset = math.hypot(mid.x - self.goal.x, mid.y - self.goal.y)
                cost[i] += cfg.goal_offset_weight * offset
        return cx, cy, cyaw, cost, dz, dy, closes, h_children

    def committed_remainder(
        self, committed: _Committed, stance: Foothold, swing: Foothold
    ) -> list[tuple[Foothold, float, float]] | None:
        """The rest of the committed plan from the current feet, if it still holds.

        It holds when the same goal is planned for, the current stance foot is (within
        ``commit_tol_m`` / ``commit_tol_rad``) one of its footholds followed by a step of the
        current swing foot, and every remaining step is still valid with the current
        obstacles and exclusions (the first one from the real feet). Sets
        :attr:`kept_committed` to the remainder's cost."""
        goal, cfg = self.goal, self.cfg
        if (committed.goal.x, committed.goal.y, committed.goal.yaw) != (goal.x, goal.y, goal.yaw):
            return None
        seq = [committed.stance] + [f for f, _, _ in committed.steps]
        lifts = [committed.swing, committed.stance] + seq[1:-1]  # lift-off of step j - 1
        start = None
        for j in range(1, len(seq)):
            # the stance foot on the step's stance foothold and the swing foot on its
            # lift-off (a plan may pass a pose twice, e.g. turning on the spot)
            if (
                seq[j].foot == swing.foot
                and _same_pose(seq[j - 1], stance, cfg.commit_tol_m, cfg.commit_tol_rad)
                and _same_pose(lifts[j - 1], swing, 2 * cfg.commit_tol_m, 2 * cfg.commit_tol_rad)
            ):
                start = j - 1
                break
        if start is None:
            return None
        rest = list(committed.steps[start:])
        here, lift = stance, swing
        for k, (f, dz, dy) in enumerate(rest):
            # the first step starts from the real feet, up to the tolerance off the plan: its
            # reach may exceed the limits by as much (the gap and obstacle checks stay)
            if not self.transition_valid(here, lift, f, dz, dy, slack=k == 0):
                return None
            here, lift = f, here
        before = committed.g[start - 1] if start > 0 else 0.0
        self.kept_committed = committed.g[-1] - before
        return rest

    def transition_valid(
        self,
        stance: Foothold,
        lift: Foothold,
        target: Foothold,
        dz: float,
        dy: float,
        slack: bool = False,
    ) -> bool:
        """Is the step from ``stance`` with the swing foot at ``lift`` to ``target`` with
        swing parameters (dz, dy) valid: the checks of the search's children (with
        ``slack``, the reach limits grown by the commitment tolerances)."""
        p, cfg = self.p, self.cfg
        if target.foot == stance.foot or lift.foot != target.foot:
            return False
        raised = _clearance(dz, dy) is not None
        reach = p.step_over_limits if raised else p.limits
        if slack:
            tm, tr = cfg.commit_tol_m, cfg.commit_tol_rad
            reach = replace(
                reach,
                max_step_length_m=reach.max_step_length_m + tm,
                max_backward_m=reach.max_backward_m + tm,
                max_width_m=reach.max_width_m + tm,
                min_width_m=max(0.5 * reach.min_width_m, reach.min_width_m - tm),
                max_turn_rad=reach.max_turn_rad + tr,
                max_inward_turn_rad=reach.max_inward_turn_rad + tr,
            )
        if not step_is_reachable(stance, target, reach)[0]:
            return False
        cx, cy, cyaw = (np.array([v]) for v in (target.x, target.y, target.yaw))
        ok = self.map.footholds_free(cx, cy, cyaw)
        ok &= self._upper_body_clear(stance.x, stance.y, cx, cy)
        ok &= soles_apart(cx, cy, cyaw, (stance.x, stance.y, stance.yaw), FOOT_GAP_M)
        if not ok[0]:
            return False
        if not self._swing_clears_stance(lift, cx, cy, cyaw, (stance.x, stance.y, stance.yaw))[0]:
            return False
        dyaw = np.array([wrap_angle(target.yaw - lift.yaw)])
        hits = self._swing_hits(
            lift.x, lift.y, lift.yaw, cx - lift.x, cy - lift.y, dyaw, np.array([dz]), np.array([dy])
        )
        if hits.any():
            return False
        if self.exclusions:
            keep = self._not_excluded(
                stance.foot, stance.x, stance.y, stance.yaw, target.foot, cx, cy, cyaw
            )
            return bool(keep[0])
        return True

    def _upper_body_clear(self, x: float, y: float, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """(k,) bool: the upper body clear of tall obstacles during the step from the stance
        foot at (x, y) to footholds (cx, cy) (k,): over the point between the feet and where
        it sways to in single support, halfway from there to the stance foot (the CoM's
        lateral swing is about a quarter of the step width)."""
        mx, my = 0.5 * (x + cx), 0.5 * (y + cy)
        k = len(mx)
        ok = self.map.upper_body_free(
            np.concatenate([mx, 0.5 * (mx + x)]), np.concatenate([my, 0.5 * (my + y)])
        )
        return ok[:k] & ok[k:]

    def _swing_clears_stance(self, lift: Foothold, cx, cy, cyaw, stance) -> np.ndarray:
        """(k,) bool: the nominal swing sole from ``lift`` to (cx, cy, cyaw) (k,) keeps
        :data:`~planner.foothold_validity.SWING_FOOT_GAP_M` from the stance sole."""
        if len(cx) == 0:
            return np.zeros(0, dtype=bool)
        line = self.p._line[None, :]
        dyaw = (cyaw - lift.yaw + math.pi) % (2.0 * math.pi) - math.pi
        sx = lift.x + line * (cx - lift.x)[:, None]
        sy = lift.y + line * (cy - lift.y)[:, None]
        syaw = lift.yaw + line * dyaw[:, None]
        apart = soles_apart(sx.ravel(), sy.ravel(), syaw.ravel(), stance, SWING_FOOT_GAP_M)
        return apart.reshape(len(cx), -1).all(axis=1)

    def _swing_hits(self, lx, ly, lyaw, ex, ey, dyaw, dz, dy) -> np.ndarray:
        """(k, n_shapes) bool: obstacles met by the swings from the lift-off (lx, ly, lyaw)
        by (ex, ey, dyaw) (k,) with offsets dz, dy (k,)."""
        p = self.p
        length = np.hypot(ex, ey)
        moves = length > 1e-9
        safe = np.maximum(length, 1e-9)
        ux = np.where(moves, ex / safe, 0.0)
        uy = np.where(moves, ey / safe, 0.0)
        line = p._line[None, :]
        sag = p._sagittal[None, :] * dy[:, None]
        sx = lx + line * ex[:, None] + sag * ux[:, None]
        sy = ly + line * ey[:, None] + sag * uy[:, None]
        syaw = (lyaw + line * dyaw[:, None]).ravel()
        sz = p._vertical[None, :] * dz[:, None]
        hits = self.map._swing_collisions(
            sx.ravel(), sy.ravel(), syaw, sz.ravel(), np.cos(syaw), np.sin(syaw)
        )
        return hits.reshape(len(ex), p._line.size, -1).any(axis=1)

    def _not_excluded(self, foot, x, y, yaw, new_foot, cx, cy, cyaw) -> np.ndarray:
        keep = np.ones(len(cx), dtype=bool)
        tol_m, tol_rad = self.cfg.exclusion_tol_m, self.cfg.exclusion_tol_rad
        for stance, foothold in self.exclusions:
            if foothold.foot != new_foot:
                continue
            if stance is not None and (
                stance.foot != foot
                or math.hypot(stance.x - x, stance.y - y) > tol_m
                or abs(wrap_angle(stance.yaw - yaw)) > tol_rad
            ):
                continue
            near = np.hypot(cx - foothold.x, cy - foothold.y) <= tol_m
            near &= np.abs((cyaw - foothold.yaw + math.pi) % (2 * math.pi) - math.pi) <= tol_rad
            keep &= ~near
        return keep

    def _step_over(self, lx, ly, ex, ey, hits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Raised swings (ok, dz, dy), each (k,), over the obstacles ``hits`` (k, n_shapes)
        of the straight steps from (lx, ly) by (ex, ey) (k,)."""
        length = np.hypot(ex, ey)
        ux, uy = ex / np.maximum(length, 1e-9), ey / np.maximum(length, 1e-9)
        used = np.flatnonzero(hits.any(axis=0))
        k = len(ex)
        start = np.zeros((k, len(used)))
        end = np.zeros((k, len(used)))
        top = np.zeros((k, len(used)))
        for col, j in enumerate(used):
            shape = self.map.shapes[j]
            proj = (
                ux[:, None] * shape.vertices[None, :, 0] + uy[:, None] * shape.vertices[None, :, 1]
            )
            base = ux * lx + uy * ly
            start[:, col] = proj.min(axis=1) - base - shape.radius
            end[:, col] = proj.max(axis=1) - base + shape.radius
            top[:, col] = shape.z_high
        ok, dz, dy = design_step_over_batch(length, start, end, top, hits[:, used])
        ok &= length > 1e-6
        return ok, dz, dy

    # Search -------------------------------------------------------------------------

    def _key(self, x: float, y: float, yaw: float, foot: str, goal: bool) -> tuple:
        r, a = self.cfg.key_resolution_m, self.cfg.key_resolution_rad
        yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
        return (foot, round(x / r), round(y / r), round(yaw / a), goal)

    def run(self) -> tuple[list[_Node], int, str]:
        cfg, p = self.cfg, self.p
        s = self.stance
        nodes = [_Node(s.x, s.y, s.yaw, s.foot, -1, 0.0, DEFAULT_CLEARANCE_M, 0.0, False, 0)]
        horizon = self.max_steps if cfg.stop_at_horizon and self.max_steps is not None else None
        budget = cfg.first_plan_expansions if self.first else cfg.max_expansions
        if self.expansion_budget is not None:
            budget = self.expansion_budget
        if self.expansion_cap is not None:
            budget = min(budget, self.expansion_cap)
        reachable = self.map.connected(
            np.array(
                [
                    sole_centres(np.array([f.x]), np.array([f.y]), np.array([f.yaw]))
                    for f in (self.stance, self.swing)
                ]
            ).reshape(2, 2),
            (self.goal.x, self.goal.y),
            GOAL_TOL_M + 0.15,
        )
        if not reachable:
            budget = min(budget, cfg.unreachable_expansions)
        weight = cfg.heuristic_weight
        hmap = self.map if cfg.grid_heuristic else None
        open_heap = [(weight * p.heuristic(s, self.goal, hmap), 0.0, 0, 0)]
        closed: set[tuple] = set()
        best_g: dict[tuple, float] = {}  # cheapest path pushed per cell
        best, best_h = 0, open_heap[0][0]
        counter = 1
        heappush, heappop = heapq.heappush, heapq.heappop
        while open_heap:
            _, neg_g, _, i = heappop(open_heap)
            n = nodes[i]
            key = self._key(n.x, n.y, n.yaw, n.foot, n.goal)
            if key in closed:
                continue
            closed.add(key)
            if n.goal:
                return nodes, i, "goal"
            if horizon is not None and n.depth >= horizon and reachable:
                return nodes, i, "horizon"
            h = p._heuristic_at(n.x, n.y, n.yaw, n.foot, self.goal, hmap)
            if h < best_h - 1e-12 or (abs(h - best_h) <= 1e-12 and n.g < nodes[best].g):
                best, best_h = i, h
            if self.expansions >= budget or (
                not cfg.deterministic and time.perf_counter() - self.t0 > self.time_limit_s
            ):
                return nodes, best, "limit" if reachable else "unreachable"
            self.expansions += 1
            # the lift-off: only its x, y, yaw are used (the parent node has them)
            lift = nodes[n.parent] if n.parent >= 0 else self.swing
            cx, cy, cyaw, cost, dz, dy, closes, hh = self._children_arrays(
                n.x, n.y, n.yaw, n.foot, lift
            )
            if len(cx) == 0:
                continue
            hh = np.where(closes, 0.0, hh)
            g = n.g + cost
            f_values = (g + weight * hh).tolist()
            g = g.tolist()
            new_foot = other_foot(n.foot)
            depth = n.depth + 1
            r, a = cfg.key_resolution_m, cfg.key_resolution_rad
            cyaw = (cyaw + math.pi) % (2.0 * math.pi) - math.pi
            keys = zip(
                np.round(cx / r).astype(int).tolist(),
                np.round(cy / r).astype(int).tolist(),
                np.round(cyaw / a).astype(int).tolist(),
                closes.tolist(),
                strict=True,
            )
            cx, cy, cyaw, dz, dy = cx.tolist(), cy.tolist(), cyaw.tolist(), dz.tolist(), dy.tolist()
            for k, (kx, ky, kyaw, goal_k) in enumerate(keys):
                key_k = (new_foot, kx, ky, kyaw, goal_k)
                gk = g[k]
                if key_k in closed or best_g.get(key_k, math.inf) <= gk:
                    continue
                best_g[key_k] = gk
                nodes.append(
                    _Node(cx[k], cy[k], cyaw[k], new_foot, i, gk, dz[k], dy[k], goal_k, depth)
                )
                heappush(open_heap, (f_values[k], -gk, counter, len(nodes) - 1))
                counter += 1
                self.generated += 1
        return nodes, best, "unreachable"


__all__ = ["AStarConfig", "AStarFootsteps", "SearchStats", "Step"]
