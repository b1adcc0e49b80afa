"""The compiled step costs and heuristics (planner.astar_cost_kernel) equal, to the bit, the
planner's numpy formulation: AStarFootsteps.base_cost, the clearance field, the path
heading of ObstacleMap.path_headings_and_geodesic and AStarFootsteps.heuristics_mid. The
search's plans depend on these numbers, so equality, not closeness, is asserted. Random
children (fixed seeds) on scenes with and without a detour, both feet, and the
configurations that switch terms off. (numba calls the C library's sin, cos, atan2 and
hypot, which numpy's float64 functions also use on this project's x86_64 machines without
AVX-512; where numpy has its own SIMD routines the two may differ in the last bit, and
this test says so.)"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from planner.astar_config import GEODESIC_CELL_M, AStarConfig
from planner.astar_cost_kernel import WEIGHT_NAMES, child_costs, pack_weights
from planner.astar_footsteps import AStarFootsteps
from planner.exceptions import PlanningError
from planner.footstep_plan import FootstepLimits
from planner.sole_geometry import SOLE_CENTRE_FORWARD_M
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"


def _numpy_costs(planner, m, goal, side, fwd, lat, turn, cx, cy, cyaw, over_cost):
    """The numpy formulation of the expansion's costs and heuristics."""
    cfg, lim = planner.config, planner.limits
    scx = cx + SOLE_CENTRE_FORWARD_M * np.cos(cyaw)
    scy = cy + SOLE_CENTRE_FORWARD_M * np.sin(cyaw)
    clearance = m.clearance(scx, scy)
    cost = planner.base_cost(fwd, side * lat, turn) + cfg.turn_weight * np.abs(turn) + over_cost
    cost = cost + cfg.clearance_weight * np.maximum(0.0, 1.0 - clearance / cfg.clearance_distance_m)
    hmap = m if cfg.grid_heuristic else None
    half_new = 0.5 * side * lim.nominal_width_m
    mx, my = cx + half_new * np.sin(cyaw), cy - half_new * np.cos(cyaw)
    d_goal = np.hypot(mx - goal.x, my - goal.y)
    geo = None
    if cfg.heading_weight > 0.0:
        ref, geo = m.path_headings_and_geodesic(
            (goal.x, goal.y), mx, my, GEODESIC_CELL_M, hmap is not None
        )
        if cfg.goal_blend_m > 0.0:
            blend = np.minimum(1.0, np.maximum(0.0, 1.0 - d_goal / cfg.goal_blend_m))
            ref = ref + blend * ((goal.yaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        deviation = np.abs((cyaw - ref + math.pi) % (2.0 * math.pi) - math.pi)
        cost = cost + cfg.heading_weight * deviation
    elif hmap is not None:
        geo = hmap.geodesic_at((goal.x, goal.y), mx, my, GEODESIC_CELL_M)
    h = planner.heuristics_mid(cyaw, d_goal, geo if hmap is not None else None, goal)
    return cost, h, scx, scy


@pytest.mark.parametrize("scene", ["paper_experiment", "walk_around_block", "flat"])
@pytest.mark.parametrize(
    "config",
    [
        {},
        {"heading_weight": 0.0},
        {"grid_heuristic": False},
        {"heading_weight": 0.0, "grid_heuristic": False, "goal_blend_m": 0.0},
    ],
)
def test_kernel_costs_equal_numpy_to_the_bit(scene: str, config: dict) -> None:
    sc = load_scene(SCENES / f"{scene}.toml")
    cfg = AStarConfig(deterministic=True, **config)
    planner = AStarFootsteps(sc.obstacles, FootstepLimits(), cfg)
    m = planner.obstacle_map((-1.0, -2.0, sc.goal.x + 1.0, 2.0))
    rng = np.random.default_rng(len(scene) + len(config))
    n = 3000
    acts = planner.actions[rng.integers(0, len(planner.actions), n)]
    x = rng.uniform(-0.5, sc.goal.x + 0.5, n)
    y = rng.uniform(-1.5, 1.5, n)
    for side in (-1.0, 1.0):
        fwd, lat, turn = acts[:, 0], side * acts[:, 1], side * acts[:, 2]
        cyaw = rng.uniform(-np.pi, np.pi, n)
        over_cost = np.where(rng.random(n) < 0.2, rng.uniform(0.0, 0.5, n), 0.0)
        ref_cost, ref_h, scx, scy = _numpy_costs(
            planner, m, sc.goal, side, fwd, lat, turn, x, y, cyaw, over_cost
        )
        w = planner.cost_weights(sc.goal, side)
        geodesic = cfg.heading_weight > 0.0 or cfg.grid_heuristic
        rasters = m.cost_rasters((sc.goal.x, sc.goal.y), GEODESIC_CELL_M, geodesic)
        cost, h = child_costs(
            fwd, lat, turn, x, y, cyaw, np.sin(cyaw), np.cos(cyaw), scx, scy, over_cost, w, rasters
        )
        assert np.array_equal(cost, ref_cost)
        assert np.array_equal(h, ref_h)


def test_pack_weights_names_every_constant() -> None:
    values = dict.fromkeys(WEIGHT_NAMES, 1.0)
    assert pack_weights(**values).shape == (len(WEIGHT_NAMES),)
    with pytest.raises(PlanningError, match="missing"):
        pack_weights(**{k: v for k, v in values.items() if k != "side"})
    with pytest.raises(PlanningError, match="unknown"):
        pack_weights(**values, extra=2.0)
