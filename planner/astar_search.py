"""One search of the A* footstep planner (:mod:`planner.astar_footsteps`, whose module
docstring describes states, actions, validity, costs, heuristic and limits).

:class:`Search` holds the state of one :meth:`~planner.astar_footsteps.AStarFootsteps.plan`:
the expansion of a state into its valid children (the hot loop: compiled kernels over the
action set, :mod:`planner.candidate_kernel`, :mod:`planner.expansion_kernel` and the checks
of :mod:`planner.footprint_kernels`, the cheap checks first; the results cached per state and
lift-off across plans, with what the search pushes of them as lists) and the weighted A*
loop itself.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, replace
from itertools import repeat

import numpy as np

from planner.astar_commitment import not_excluded
from planner.astar_config import GEODESIC_CELL_M, GOAL_TOL_M, PLAN_GOAL_TOL_M, PLAN_GOAL_TOL_RAD
from planner.astar_swing import (
    is_raised,
    raise_swings,
    step_foothold,
    swing_clears_stance,
    swing_hits,
    upper_body_clear,
    upper_body_need,
)
from planner.candidate_kernel import candidate_steps
from planner.connectivity import REGION_MARGIN_M
from planner.exceptions import PlanningError
from planner.expansion_kernel import placed_candidates, priced_children
from planner.foothold_validity import (
    DEFAULT_CELL_M,
    FOOT_GAP_M,
    GEODESIC_STRETCH,
    SOLE_CENTRE_FORWARD_M,
    SWING_FOOT_GAP_M,
    sole_centres,
    soles_apart,
)
from planner.footstep_plan import (
    Foothold,
    foothold_at,
    goal_reached,
    other_foot,
    stance_midpoint,
    step_in_stance_frame,
    step_is_reachable,
    wrap_angle,
)
from planner.swing_parameters import NOMINAL_DZ_M
from scenes import Pose2D

#: The longest side [m] of the box around a course's start, goals and obstacles' centres
#: that the obstacle map covers (`check_search_area`): its cells of `DEFAULT_CELL_M` grow
#: with the square of the side (50 m: about 1.4 GB for the whole run, 2 km: 75 GB).
MAX_SEARCH_SIDE_M = 50.0
SNAP_RADIUS_M = 1.0  # try the exact goal foothold within this midpoint distance [m]
SIDE_BY_SIDE_TOL = 1e-6  # a closing step: (0, nominal width, 0) within this [m, rad]
_NO_SWINGS = np.zeros((4, 0))  # priced_children's swings when every nominal swing is clear
_NO_SNAP = np.zeros(0)  # candidate_steps' "no exact goal foothold"


@dataclass(slots=True)
class Node:
    """A search state: the foot placed last at (x, y, yaw), reached from ``parent`` (an
    index, -1 for the root, whose lift-off is the given swing foot) with path cost ``g``,
    swing (dz, dy) [m], ``goal`` whether it closes at the goal, ``depth`` steps deep, ``h``
    its heuristic (:meth:`~planner.astar_footsteps.AStarFootsteps.heuristic_at`)."""

    x: float
    y: float
    yaw: float
    foot: str
    parent: int
    g: float
    dz: float
    dy: float
    goal: bool
    depth: int
    h: float


@dataclass(frozen=True)
class Step:
    """A successor of a search state (public for tests and tools).

    Attributes:
        foothold: The new foothold (with ``swing`` set and ``step_over`` for a step over).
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


def search_region(feet, goal: Pose2D, obstacles, padding_m: float) -> tuple[float, ...]:
    """The search area (x0, y0, x1, y1) [m]: the box around feet, goal and obstacles grown
    by ``padding_m``."""
    xs = [f.x for f in feet] + [goal.x]
    ys = [f.y for f in feet] + [goal.y]
    for o in obstacles:
        xs.append(o.pos[0])
        ys.append(o.pos[1])
    pad = padding_m
    return (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)


def check_search_area(start: Pose2D, goals, obstacles) -> None:
    """Raise unless the box around `start`, the `goals` and the obstacles' centres (the
    search areas of a course's plans, before their padding) fits the obstacle map: at most
    `MAX_SEARCH_SIDE_M` on a side.

    Raises:
        PlanningError: A side is longer, naming both sides and the limit.
    """
    goals = list(goals)
    x0, y0, x1, y1 = search_region([start, *goals[:-1]], goals[-1], obstacles, 0.0)
    if max(x1 - x0, y1 - y0) > MAX_SEARCH_SIDE_M:
        raise PlanningError(
            f"the course is {x1 - x0:.4g} m x {y1 - y0:.4g} m (the box around the start, the "
            f"goals and the obstacles' centres); the A* footstep planner maps at most "
            f"{MAX_SEARCH_SIDE_M:g} m x {MAX_SEARCH_SIDE_M:g} m (in {DEFAULT_CELL_M * 100:g} cm "
            "cells); bring the goal and the obstacles closer to the start"
        )


class Search:
    """One A* search (state of :meth:`AStarFootsteps.plan`).

    Args:
        planner: The :class:`~planner.astar_footsteps.AStarFootsteps` (its limits, config,
            actions, costs, heuristic, swing samples, obstacle map and expansion cache).
        stance, swing: The current feet; goal: the goal stance's midpoint.
        exclusions: (stance or None, foothold) pairs to avoid.
        t0: Start of the planning (on the planner's ``clock``) [s].
        region: The search area, default :func:`search_region`.
        max_steps: The plan's horizon; first: the first plan (its limits).

    Attributes:
        expansion_cap: Fewer expansions (a committed plan holds), or None.
        expansion_budget: Other expansions (it no longer holds), or None.
    """

    def __init__(
        self,
        planner,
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
        self.expansion_cap: int | None = None
        self.expansion_budget: int | None = None
        self.p = planner
        self.cfg = planner.config
        self.goal = goal
        self.stance = stance
        self.swing = swing
        self.exclusions = exclusions
        self.t0 = t0
        pad = self.cfg.search_padding_m
        self.region = region or search_region([stance, swing], goal, planner.scene_obstacles, pad)
        self.map = planner.obstacle_map(self.region)
        self.cache = planner.expansion_cache(self.map, goal)
        self.escaping = False  # the root's expansion with the escape rule (upper_body_clear)
        self._nominal_z = planner.swing_samples.vertical * NOMINAL_DZ_M  # nominal swing's soles
        self._weights = (planner.cost_weights(goal, -1.0), planner.cost_weights(goal, 1.0))
        self._consts = tuple(self._side_consts(side) for side in (-1.0, 1.0))
        self._templates: dict[tuple, np.ndarray] = {}  # the action set's candidates
        lim = planner.limits
        self._limits = np.array([
            lim.nominal_width_m, lim.max_inward_turn_rad, lim.max_turn_rad,
            lim.max_step_length_m, lim.max_width_m, lim.min_width_m,
        ])  # fmt: skip
        self._goal_values = np.array([goal.x, goal.y, goal.yaw, cfg.goal_blend_m,
                                      float(cfg.nominal_actions), GEODESIC_STRETCH])  # fmt: skip
        self.expansions = 0
        self.generated = 0

    def _side_consts(self, side: float) -> np.ndarray:
        """:func:`~planner.expansion_kernel.priced_children`'s ``consts`` of steps of the
        foot on ``side`` (+1 left, -1 right)."""
        width, goal, cfg = self.p.limits.nominal_width_m, self.goal, self.cfg
        return np.array([NOMINAL_DZ_M, SOLE_CENTRE_FORWARD_M, side, width, SIDE_BY_SIDE_TOL,
                         goal.x, goal.y, PLAN_GOAL_TOL_M, cfg.key_resolution_m,
                         cfg.key_resolution_rad])  # fmt: skip

    # Candidate generation ------------------------------------------------------------

    def children(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> list[Step]:
        """The valid steps from the stance (x, y, yaw, foot) with the swing foot at ``lift``."""
        out = self.expand(x, y, yaw, foot, lift)
        new_foot = other_foot(foot)
        steps = []
        for cx, cy, cyaw, cost, dz, dy, closes in zip(*out, strict=True):
            foothold = step_foothold(new_foot, cx, cy, 0.0, wrap_angle(cyaw), float(dz), float(dy))
            steps.append(Step(foothold, float(cost), float(dz), float(dy), bool(closes)))
        return steps

    def reference_headings(self, mx: np.ndarray, my: np.ndarray) -> np.ndarray:
        """Path heading [rad] at midpoints (mx, my) (k,): the geodesic's direction
        (:meth:`~planner.foothold_validity.ObstacleMap.path_headings`), turned towards the
        goal yaw within ``goal_blend_m`` of the goal."""
        goal, cfg = self.goal, self.cfg
        ref = self.map.path_headings((goal.x, goal.y), mx, my, GEODESIC_CELL_M)
        if cfg.goal_blend_m > 0.0:
            d = np.hypot(mx - goal.x, my - goal.y)
            blend = np.minimum(1.0, np.maximum(0.0, 1.0 - d / cfg.goal_blend_m))
            ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        return ref

    def _reference_heading_at(self, mx: float, my: float) -> float:
        """:meth:`reference_headings` at one midpoint (the same arithmetic on floats)."""
        goal, cfg = self.goal, self.cfg
        ref = self.map.path_heading_at((goal.x, goal.y), mx, my, GEODESIC_CELL_M)
        if cfg.goal_blend_m > 0.0:
            d = float(np.hypot(mx - goal.x, my - goal.y))
            blend = min(1.0, max(0.0, 1.0 - d / cfg.goal_blend_m))
            ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        return ref

    def expand(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> tuple:
        """Valid children as arrays (x, y, yaw, cost, dz, dy, closes_at_goal), each (k,),
        inside the search area and not excluded."""
        return self.children_arrays(x, y, yaw, foot, lift)[:7]

    def children_arrays(self, x, y, yaw, foot: str, lift) -> tuple:
        """:meth:`expand` and the children's heuristics (the 8th array, see
        :meth:`AStarFootsteps.heuristics`); cached per state and lift-off."""
        out, inside, _ = self._entry(x, y, yaw, foot, lift)
        return out[:8] if inside else self._kept(x, y, yaw, foot, out)[:8]

    def _entry(self, x, y, yaw, foot: str, lift) -> tuple:
        """The cached expansion (:meth:`_expand`'s arrays, whether all its children lie in
        the search area without exclusions (by their bounds), what the search pushes of them
        as lists: (x, y, wrapped yaw, dz, dy, goal, cost, weighted heuristic (0 where it
        closes), key, popped heuristic))."""
        key = (foot, x, y, yaw, lift.x, lift.y, lift.yaw, self.escaping)
        entry = self.cache.get(key)
        if entry is None:
            out = self._expand(x, y, yaw, foot, lift)
            entry = self.cache[key] = (out, tuple(out[8].tolist()), self._lists(foot, out))
        out, (x0, x1, y0, y1), lists = entry
        r = self.region
        inside = x0 >= r[0] and x1 <= r[2] and y0 >= r[1] and y1 <= r[3] and not self.exclusions
        return out, inside, lists

    def _kept(self, x, y, yaw, foot: str, out) -> tuple:
        """The arrays ``out`` of the children in the search area and not excluded."""
        cx, cy, cyaw = out[0], out[1], out[2]
        r = self.region
        keep = (cx >= r[0]) & (cx <= r[2]) & (cy >= r[1]) & (cy <= r[3])
        if self.exclusions:
            keep &= not_excluded(
                self.exclusions, self.cfg, foot, x, y, yaw, other_foot(foot), cx, cy, cyaw
            )
        if keep.all():
            return out
        return tuple(v if j == 8 else v[keep] for j, v in enumerate(out))  # 8: the bounds

    def _lists(self, foot: str, out) -> tuple:
        """:meth:`_entry`'s lists of the children's arrays ``out``."""
        closes = out[6]
        weighted = np.where(closes, 0.0, self.cfg.heuristic_weight * out[7])
        goals = closes.tolist()
        keys = list(zip(repeat(other_foot(foot)), *(v.tolist() for v in out[9:12]), goals))
        x, y, yaw, dz, dy, cost, weighted, h = (
            v.tolist() for v in (out[0], out[1], out[12], out[4], out[5], out[3], weighted, out[13])
        )
        return x, y, yaw, dz, dy, goals, cost, weighted, keys, h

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

    def _rasters(self) -> tuple:
        """The rasters that price a step (:meth:`ObstacleMap.cost_rasters`; the geodesic's
        when the heading term or the grid heuristic needs it)."""
        geodesic = self.cfg.heading_weight > 0.0 or self.cfg.grid_heuristic
        return self.map.cost_rasters((self.goal.x, self.goal.y), GEODESIC_CELL_M, geodesic)

    def _snap(self, x, y, yaw, foot, new_foot, side, c, s) -> np.ndarray:
        """The exact goal foothold (forward, lateral, turn) in the stance frame when the
        closed stance is near the goal and it is reachable, else empty."""
        lim = self.p.limits
        half = -0.5 * side * lim.nominal_width_m
        mid_x, mid_y = x - half * s, y + half * c
        if math.hypot(mid_x - self.goal.x, mid_y - self.goal.y) < SNAP_RADIUS_M:
            target = foothold_at(self.goal, new_foot, lim.nominal_width_m)
            here = Foothold(foot, x, y, 0.0, yaw)
            if step_is_reachable(here, target, lim)[0]:
                return np.array(step_in_stance_frame(here, target), dtype=float)
        return _NO_SNAP

    def _candidates(self, x, y, yaw, foot, new_foot, side, c, s) -> np.ndarray:
        """The candidate steps as :func:`~planner.expansion_kernel.priced_children`'s
        ``cand`` (9, k): forward, lateral, turn (stance frame), their yaw and its cos/sin
        (rows 0-2, 5-7; rows 3, 4 the kernel's), whether only a step over (row 8): the
        action set (without the step-over ones far from obstacles), the nominal steps
        (:meth:`_nominal`, compiled: :func:`~planner.candidate_kernel.candidate_steps`) and,
        near the goal, the exact goal foothold."""
        cfg, lim, goal = self.cfg, self.p.limits, self.goal
        far = self.map.clearance_at(x, y) > cfg.max_step_over_length_m + 0.5
        template = self._templates.get((far, side))
        if template is None:
            acts = self.p.actions_far if far else self.p.actions
            template = np.zeros((9, len(acts)))
            template[0], template[1], template[2] = acts[:, 0], side * acts[:, 1], side * acts[:, 2]
            template[8] = acts[:, 3] > 0.0
            self._templates[(far, side)] = template
        half = 0.5 * side * lim.nominal_width_m
        m0x, m0y = x - half * s, y + half * c  # closed stance of the stance foot
        to_goal = math.hypot(goal.x - m0x, goal.y - m0y)
        state = np.array([x, y, yaw, side, m0x, m0y, to_goal])
        heading = cfg.nominal_actions  # the nominal steps follow the geodesic's heading
        rasters = self.map.cost_rasters((goal.x, goal.y), GEODESIC_CELL_M, heading)
        snap = self._snap(x, y, yaw, foot, new_foot, side, c, s)
        cand = candidate_steps(template, state, self._limits, self._goal_values, rasters, snap)
        np.cos(cand[5], out=cand[6])
        np.sin(cand[5], out=cand[7])
        return cand

    def _swings(self, lift, cand, idx, hits) -> np.ndarray:
        """(valid, dz, dy, over_cost) (4, q) of the q placeable candidates ``idx`` of ``cand``
        whose nominal swings meet ``hits`` (q, n_shapes): the nominal swing must miss
        every obstacle, or a raised one over the low obstacles it meets; longer steps are
        valid only as steps over (a short raised one carries the step-over cost)."""
        p, cfg = self.p, self.cfg
        cx, cy, cyaw, only_over = cand[3][idx], cand[4][idx], cand[5][idx], cand[8][idx] > 0.0
        out = np.zeros((4, len(idx)))
        out[1] = NOMINAL_DZ_M
        hit_any = hits.any(axis=1)
        valid = ~(only_over & ~hit_any)  # longer steps only over an obstacle
        lx, ly, lyaw = lift.x, lift.y, lift.yaw
        j = np.flatnonzero(hit_any & valid)
        ex, ey = cx[j] - lx, cy[j] - ly
        dyaw = (cyaw[j] - lyaw + math.pi) % (2.0 * math.pi) - math.pi
        ok, dz_j, dy_j = raise_swings(self.map, lx, ly, ex, ey, hits[j])
        if ok.any():
            # The raised swing must clear everything (also what it now passes).
            moves = (ex[ok], ey[ok], dyaw[ok], dz_j[ok], dy_j[ok])
            again = swing_hits(self.map, p.swing_samples, lx, ly, lyaw, *moves).any(axis=1)
            ok[np.flatnonzero(ok)[again]] = False
        valid[j[~ok]] = False
        raised = j[ok]
        out[0], out[1, raised], out[2, raised] = valid, dz_j[ok], dy_j[ok]
        out[3, raised] = cfg.step_over_height_weight * (dz_j[ok] - NOMINAL_DZ_M)
        short = raised[cand[0][idx][raised] <= p.limits.max_step_length_m + 1e-9]
        out[3, short] += cfg.step_over_cost  # longer ones carry it in the base cost
        return out

    def _expand(self, x: float, y: float, yaw: float, foot: str, lift: Foothold) -> tuple:
        """:meth:`children_arrays` before the search area and exclusions (uncached), then
        the children's bounds (4,) and their keys' cells, wrapped yaws and popped heuristics
        (:func:`~planner.expansion_kernel.priced_children`): the candidates' checks, swings
        and prices in compiled kernels (:mod:`planner.expansion_kernel`)."""
        new_foot = other_foot(foot)
        side = 1.0 if new_foot == "left" else -1.0
        c, s = math.cos(yaw), math.sin(yaw)
        cand = self._candidates(x, y, yaw, foot, new_foot, side, c, s)
        stance = np.array([x, y, yaw, c, s])
        need = upper_body_need(self.map, x, y, (lift.x, lift.y) if self.escaping else None)
        checks, maps = self.map.step_checks((FOOT_GAP_M, SWING_FOOT_GAP_M), need)
        lift_pose = np.array([lift.x, lift.y, lift.yaw])
        line = self.p.swing_samples.line
        idx, hits, any_hit = placed_candidates(
            stance, cand, lift_pose, line, self._nominal_z, checks, maps, self.map.packed_shapes
        )
        swings = self._swings(lift, cand, idx, hits) if any_hit else _NO_SWINGS
        out = priced_children(
            cand, idx, swings, any_hit, stance, self._consts[side > 0], self._weights[side > 0],
            self._rasters(),
        )  # fmt: skip
        cx, cy, cyaw, cost, closes = out[0], out[1], out[2], out[3], out[6]
        if closes.any():
            self._closing(foot, x, y, yaw, new_foot, cx, cy, cyaw, cost, closes)
        return out

    def _closing(self, foot, x, y, yaw, new_foot, cx, cy, cyaw, cost, closes) -> None:
        """Of the side-by-side candidates ``closes`` near the goal (changed in place), those
        that close at the goal; their ``cost`` (in place) gains the goal offset term."""
        cfg = self.cfg
        # (goal_reached's distance test was first, on all at once, with 1 nm to spare:
        # priced_children's hypot and goal_reached's math.hypot may differ in the last bit)
        for i in np.flatnonzero(closes):
            here = Foothold(foot, x, y, 0.0, yaw)
            there = Foothold(new_foot, float(cx[i]), float(cy[i]), 0.0, wrap_angle(float(cyaw[i])))
            closes[i] = goal_reached(here, there, self.goal, PLAN_GOAL_TOL_M, PLAN_GOAL_TOL_RAD)
            if closes[i]:
                mid = stance_midpoint(here, there)
                offset = math.hypot(mid.x - self.goal.x, mid.y - self.goal.y)
                cost[i] += cfg.goal_offset_weight * offset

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
        raised = is_raised(dz, dy)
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
        ok &= upper_body_clear(self.map, stance.x, stance.y, cx, cy)
        ok &= soles_apart(cx, cy, cyaw, (stance.x, stance.y, stance.yaw), FOOT_GAP_M)
        if not ok[0]:
            return False
        stance_pose = (stance.x, stance.y, stance.yaw)
        if not swing_clears_stance(p.swing_samples.line, lift, cx, cy, cyaw, stance_pose)[0]:
            return False
        dyaw = np.array([wrap_angle(target.yaw - lift.yaw)])
        ex, ey = cx - lift.x, cy - lift.y
        dz_a, dy_a = np.array([dz]), np.array([dy])
        samples = p.swing_samples
        hits = swing_hits(self.map, samples, lift.x, lift.y, lift.yaw, ex, ey, dyaw, dz_a, dy_a)
        if hits.any():
            return False
        if self.exclusions:
            keep = not_excluded(
                self.exclusions, cfg, *(stance.foot, *stance_pose), target.foot, cx, cy, cyaw
            )
            return bool(keep[0])
        return True

    # Search -------------------------------------------------------------------------

    def _key(self, x: float, y: float, yaw: float, foot: str, goal: bool) -> tuple:
        r, a = self.cfg.key_resolution_m, self.cfg.key_resolution_rad
        yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
        return (foot, round(x / r), round(y / r), round(yaw / a), goal)

    def _budget(self) -> tuple[int, bool]:
        """(most expansions, goal reachable by the connectivity test) of this search."""
        cfg = self.cfg
        budget = cfg.first_plan_expansions if self.first else cfg.max_expansions
        if self.expansion_budget is not None:
            budget = self.expansion_budget
        if self.expansion_cap is not None:
            budget = min(budget, self.expansion_cap)
        feet = (self.stance, self.swing)
        xs, ys, yaws = (np.array([getattr(f, a) for f in feet]) for a in ("x", "y", "yaw"))
        starts = np.stack(sole_centres(xs, ys, yaws), axis=1)  # (2, 2): per foot (x, y)
        # no foothold outside the region is expanded: the foot centres stay within it (+ m)
        r, m = self.region, REGION_MARGIN_M
        goal, within = (self.goal.x, self.goal.y), (r[0] - m, r[1] - m, r[2] + m, r[3] + m)
        reachable = self.map.connectivity.connected(starts, goal, GOAL_TOL_M + 0.15, within)
        if not reachable:
            budget = min(budget, cfg.unreachable_expansions)
        return budget, reachable

    def run(self) -> tuple[list[Node], int, str]:
        """Search; returns (nodes, index of the plan's last node, reason)."""
        cfg, p = self.cfg, self.p
        s = self.stance
        hmap = self.map if cfg.grid_heuristic else None
        h0 = p.heuristic_at(s.x, s.y, s.yaw, s.foot, self.goal, hmap)
        nodes = [Node(s.x, s.y, s.yaw, s.foot, -1, 0.0, NOMINAL_DZ_M, 0.0, False, 0, h0)]
        horizon = self.max_steps if cfg.stop_at_horizon and self.max_steps is not None else None
        budget, reachable = self._budget()
        weight = cfg.heuristic_weight
        open_heap = [(weight * p.heuristic(s, self.goal, hmap), 0.0, 0, 0)]
        closed: set[tuple] = set()
        best_g: dict[tuple, float] = {}  # cheapest path pushed per cell
        best, best_h = 0, open_heap[0][0]
        heappop = heapq.heappop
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
            h = n.h
            if h < best_h - 1e-12 or (abs(h - best_h) <= 1e-12 and n.g < nodes[best].g):
                best, best_h = i, h
            if self.expansions >= budget or (
                not cfg.deterministic and self.p.clock() - self.t0 > self.time_limit_s
            ):
                return nodes, best, "limit" if reachable else "unreachable"
            self.expansions += 1
            self._push_children(i, n, nodes, open_heap, closed, best_g)
        return nodes, best, "unreachable"

    def _push_children(self, i: int, n: Node, nodes, open_heap, closed, best_g) -> None:
        """Expand node ``i`` (``n``): append its children not yet closed or reached more
        cheaply to ``nodes`` and push them on ``open_heap`` (priority g plus the weighted
        heuristic, numpy's order of the sums)."""
        # the lift-off: only its x, y, yaw are used (the parent node has them)
        lift = nodes[n.parent] if n.parent >= 0 else self.swing
        lists = self._pushed(n, lift)
        if not lists[0] and n.parent < 0:
            # the robot stands where no step keeps the upper body 0.38 m from tall obstacles
            # (its feet land 1-4 cm off the plan): from here only, any step that brings it
            # no closer (else the search ended "unreachable" beside a post, the way open)
            self.escaping = True
            lists = self._pushed(n, lift)
            self.escaping = False
        cx, cy, cyaw, dz, dy, goals, cost, weighted, keys, pop_h = lists
        new_foot, depth, g0 = other_foot(n.foot), n.depth + 1, n.g
        heappush = heapq.heappush
        for k, key_k in enumerate(keys):
            gk = g0 + cost[k]
            if key_k in closed or best_g.get(key_k, math.inf) <= gk:
                continue
            best_g[key_k] = gk
            node = Node(cx[k], cy[k], cyaw[k], new_foot, i, gk, dz[k], dy[k], goals[k], depth,
                        pop_h[k])  # fmt: skip
            nodes.append(node)
            heappush(open_heap, (gk + weighted[k], -gk, len(nodes) - 1, len(nodes) - 1))
            self.generated += 1

    def _pushed(self, n: Node, lift) -> tuple:
        """:meth:`_entry`'s lists of the children of node ``n`` in the search area and not
        excluded."""
        out, inside, lists = self._entry(n.x, n.y, n.yaw, n.foot, lift)
        if inside:
            return lists
        return self._lists(n.foot, self._kept(n.x, n.y, n.yaw, n.foot, out))


__all__ = ["Node", "Search", "Step", "search_region"]
