"""The A* expansion's numpy formulation, as it ran before `planner/expansion_kernel.py`
compiled its glue: the reference the compiled expansion is checked against, to the bit
(`tests/test_expansion_kernel.py`). The checks' and prices' own kernels
(`placeable_steps`, `child_costs`) are the search's; only the arithmetic between them is
restated here, as it was.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from planner.astar_config import GEODESIC_CELL_M, PLAN_GOAL_TOL_M, PLAN_GOAL_TOL_RAD
from planner.astar_cost_kernel import child_costs
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.astar_search import SIDE_BY_SIDE_TOL, SNAP_RADIUS_M, Search
from planner.astar_swing import raise_swings, shortest_step_overs, swing_hits, upper_body_need
from planner.foothold_validity import FOOT_GAP_M, SOLE_CENTRE_FORWARD_M, SWING_FOOT_GAP_M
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
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"


def reached_states(name: str, count: int):
    """A search of scene ``name`` and ``count`` (stance node, lift-off) pairs that its
    expansions reached (evenly spread over its nodes, the root first)."""
    scene = load_scene(SCENES / f"{name}.toml")
    config = AStarConfig(deterministic=True, first_plan_expansions=400)
    planner = AStarFootsteps(scene.obstacles, config=config)
    width = planner.limits.nominal_width_m
    stance = foothold_at(scene.start, "right", width)
    swing = foothold_at(scene.start, "left", width)
    search = Search(planner, stance, swing, scene.goal, [], 0.0, first=True)
    nodes, _, _ = search.run()
    picks = np.linspace(1, len(nodes) - 1, min(count, len(nodes) - 1)).astype(int)
    pairs = [(nodes[0], swing)] + [(nodes[i], nodes[nodes[i].parent]) for i in picks]
    return Search(planner, stance, swing, scene.goal, [], 0.0, first=True), pairs


def actions(search, x, y, yaw, foot, new_foot, side, c, s) -> tuple:
    """The candidate steps (forward, lateral, turn, only_over) (k,) in the stance frame."""
    p, cfg, lim = search.p, search.cfg, search.p.limits
    far = search.map.clearance_at(x, y) > cfg.max_step_over_length_m + 0.5
    acts = p.actions_far if far else p.actions
    fwd, lat, turn = acts[:, 0], side * acts[:, 1], side * acts[:, 2]
    only_over = acts[:, 3] > 0.0
    extra = []
    if cfg.nominal_actions:
        extra.append(search._nominal(x, y, yaw, c, s, side))
    half = -0.5 * side * lim.nominal_width_m
    mid_x, mid_y = x - half * s, y + half * c
    if math.hypot(mid_x - search.goal.x, mid_y - search.goal.y) < SNAP_RADIUS_M:
        target = foothold_at(search.goal, new_foot, lim.nominal_width_m)
        here = Foothold(foot, x, y, 0.0, yaw)
        if step_is_reachable(here, target, lim)[0]:
            f, l_, t_ = step_in_stance_frame(here, target)
            extra.append((np.array([f]), np.array([l_]), np.array([t_])))
    if extra:
        fwd = np.concatenate([fwd] + [v[0] for v in extra])
        lat = np.concatenate([lat] + [v[1] for v in extra])
        turn = np.concatenate([turn] + [v[2] for v in extra])
        only_over = np.concatenate([only_over, np.zeros(len(fwd) - len(only_over), bool)])
    return fwd, lat, turn, only_over


def swings(search, lift, only_over, cx, cy, cyaw, hits) -> tuple:
    """(valid, dz, dy, over_cost, raised) (k,) of the placeable candidates."""
    p, cfg = search.p, search.cfg
    k = len(cx)
    dz, dy = np.full(k, NOMINAL_DZ_M), np.zeros(k)
    hit_any = hits.any(axis=1)
    valid = ~(only_over & ~hit_any)
    over_cost = np.zeros(k)
    if hit_any.any():
        lx, ly, lyaw = lift.x, lift.y, lift.yaw
        j = np.flatnonzero(hit_any & valid)
        ex, ey = cx[j] - lx, cy[j] - ly
        dyaw = (cyaw[j] - lyaw + math.pi) % (2.0 * math.pi) - math.pi
        ok, dz_j, dy_j = raise_swings(search.map, lx, ly, ex, ey, hits[j])
        if ok.any():
            moves = (ex[ok], ey[ok], dyaw[ok], dz_j[ok], dy_j[ok])
            again = swing_hits(search.map, p.swing_samples, lx, ly, lyaw, *moves).any(axis=1)
            ok[np.flatnonzero(ok)[again]] = False
        valid[j[~ok]] = False
        dz[j[ok]], dy[j[ok]] = dz_j[ok], dy_j[ok]
        over_cost[j[ok]] = cfg.step_over_height_weight * (dz_j[ok] - NOMINAL_DZ_M)
        return valid, dz, dy, over_cost, j[ok]
    return valid, dz, dy, over_cost, None


def closing(search, foot, x, y, yaw, new_foot, cx, cy, cyaw, cost, closes) -> None:
    """The side-by-side candidates that close at the goal, their goal offset cost."""
    goal = search.goal
    near = np.hypot(0.5 * (x + cx) - goal.x, 0.5 * (y + cy) - goal.y)
    closes &= near <= PLAN_GOAL_TOL_M + 1e-9
    for i in np.flatnonzero(closes):
        here = Foothold(foot, x, y, 0.0, yaw)
        there = Foothold(new_foot, float(cx[i]), float(cy[i]), 0.0, wrap_angle(float(cyaw[i])))
        closes[i] = goal_reached(here, there, goal, PLAN_GOAL_TOL_M, PLAN_GOAL_TOL_RAD)
        if closes[i]:
            mid = stance_midpoint(here, there)
            cost[i] += search.cfg.goal_offset_weight * math.hypot(mid.x - goal.x, mid.y - goal.y)


def expand(search, x, y, yaw, foot, lift) -> tuple:
    """(cx, cy, cyaw, cost, dz, dy, closes, h) (k,): `Search._expand` in numpy."""
    cfg, lim = search.cfg, search.p.limits
    new_foot = other_foot(foot)
    side = 1.0 if new_foot == "left" else -1.0
    c, s = math.cos(yaw), math.sin(yaw)
    fwd, lat, turn, only_over = actions(search, x, y, yaw, foot, new_foot, side, c, s)
    cx, cy, cyaw = x + c * fwd - s * lat, y + s * fwd + c * lat, yaw + turn
    cos_c, sin_c = np.cos(cyaw), np.sin(cyaw)
    need = upper_body_need(search.map, x, y, (lift.x, lift.y) if search.escaping else None)
    idx, hits = search.map.placeable_steps(
        (x, y, yaw), cx, cy, cyaw, cos_c, sin_c, (lift.x, lift.y, lift.yaw),
        search.p.swing_samples.line, search._nominal_z, (FOOT_GAP_M, SWING_FOOT_GAP_M), need,
    )  # fmt: skip
    fwd, lat, turn, cx, cy, cyaw, only_over = (
        v[idx] for v in (fwd, lat, turn, cx, cy, cyaw, only_over)
    )
    if len(idx) == 0:
        dz, dy = np.full(0, NOMINAL_DZ_M), np.zeros(0)
        return cx, cy, cyaw, np.zeros(0), dz, dy, np.zeros(0, dtype=bool), np.zeros(0)
    scx = cx + SOLE_CENTRE_FORWARD_M * cos_c[idx]
    scy = cy + SOLE_CENTRE_FORWARD_M * sin_c[idx]
    valid, dz, dy, over_cost, raised = swings(search, lift, only_over, cx, cy, cyaw, hits)
    valid = shortest_step_overs(valid, only_over, fwd)
    if raised is not None:
        short = fwd[raised] <= lim.max_step_length_m + 1e-9
        over_cost[raised[short]] += cfg.step_over_cost
    sel = np.flatnonzero(valid)
    fwd, lat, turn, cx, cy, cyaw, dz, dy, over_cost, scx, scy = (
        v[sel] for v in (fwd, lat, turn, cx, cy, cyaw, dz, dy, over_cost, scx, scy)
    )
    cos_f, sin_f = cos_c[idx][sel], sin_c[idx][sel]
    geodesic = cfg.heading_weight > 0.0 or cfg.grid_heuristic
    rasters = search.map.cost_rasters((search.goal.x, search.goal.y), GEODESIC_CELL_M, geodesic)
    cost, h = child_costs(
        fwd, lat, turn, cx, cy, cyaw, sin_f, cos_f, scx, scy, over_cost,
        search._weights[side > 0], rasters,
    )  # fmt: skip
    closes = (
        (np.abs(fwd) < SIDE_BY_SIDE_TOL)
        & (np.abs(side * lat - lim.nominal_width_m) < SIDE_BY_SIDE_TOL)
        & (np.abs(turn) < SIDE_BY_SIDE_TOL)
    )
    if closes.any():
        closing(search, foot, x, y, yaw, new_foot, cx, cy, cyaw, cost, closes)
    return cx, cy, cyaw, cost, dz, dy, closes, h


def push_keys(cx, cy, cyaw, cfg) -> tuple:
    """The closed-set keys' cells and the wrapped yaws of children at (cx, cy, cyaw), as
    `Search._push_children` computed them in numpy."""
    r, a = cfg.key_resolution_m, cfg.key_resolution_rad
    yaw = (cyaw + math.pi) % (2.0 * math.pi) - math.pi
    keys = (np.round(cx / r).astype(int), np.round(cy / r).astype(int))
    return *keys, np.round(yaw / a).astype(int), yaw
