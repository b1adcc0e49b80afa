"""The planner's fast paths (scalar look-ups, shared samples, cached heuristics) give exactly
what the general functions give."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from planner.astar_config import GEODESIC_CELL_M
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.astar_search import Search
from planner.foothold_validity import (
    ObstacleMap,
    points_shape_distance,
    shape_edges,
    sole_centres,
    soles_apart,
)
from planner.footstep_plan import FootstepLimits, foothold_at
from planner.sole_geometry import points_shape_distance_xy
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"


@pytest.fixture(scope="module")
def setup():
    scene = load_scene(SCENES / "slalom.toml")
    planner = AStarFootsteps(scene.obstacles, FootstepLimits(), AStarConfig(deterministic=True))
    stance = foothold_at(scene.start, "right", 0.19)
    swing = foothold_at(scene.start, "left", 0.19)
    search = Search(planner, stance, swing, scene.goal, [], 0.0)
    rng = np.random.default_rng(3)
    x0, y0, x1, y1 = search.region
    x = rng.uniform(x0 - 1.0, x1 + 1.0, 400)
    y = rng.uniform(y0 - 1.0, y1 + 1.0, 400)
    yaw = rng.uniform(-4.0, 4.0, 400)
    return scene, planner, search, x, y, yaw


def test_scalar_lookups_equal_the_batched_ones(setup) -> None:
    scene, planner, search, x, y, yaw = setup
    m = search.map
    goal_xy = (scene.goal.x, scene.goal.y)
    heading = m.path_headings(goal_xy, x, y, GEODESIC_CELL_M)
    geo = m.geodesic_at(goal_xy, x, y, GEODESIC_CELL_M)
    both = m.path_headings_and_geodesic(goal_xy, x, y, GEODESIC_CELL_M, True)
    assert np.array_equal(both[0], heading) and np.array_equal(both[1], geo)
    clearance = m.clearance(x, y)
    ref = search.reference_headings(x, y)
    for i in range(len(x)):
        assert m.path_heading_at(goal_xy, float(x[i]), float(y[i]), GEODESIC_CELL_M) == heading[i]
        assert m.geodesic_at_point(goal_xy, float(x[i]), float(y[i]), GEODESIC_CELL_M) == geo[i]
        assert m.clearance_at(float(x[i]), float(y[i])) == clearance[i]
        assert search._reference_heading_at(float(x[i]), float(y[i])) == ref[i]
    for foot in ("left", "right"):
        for hmap in (None, m):
            h = planner.heuristics(x, y, yaw, foot, scene.goal, hmap)
            for i in range(len(x)):
                args = (float(x[i]), float(y[i]), float(yaw[i]), foot, scene.goal, hmap)
                assert planner.heuristic_at(*args) == h[i]


def test_collision_helpers_equal_the_public_ones(setup) -> None:
    _, _, search, x, y, yaw = setup
    m = search.map
    c, s = np.cos(yaw), np.sin(yaw)
    assert np.array_equal(m.footholds_free_trig(x, y, yaw, c, s), m.footholds_free(x, y, yaw))
    z = np.linspace(0.0, 0.2, len(x))
    assert np.array_equal(
        m.swing_collisions_trig(x, y, yaw, z, c, s), m.swing_collisions(x, y, yaw, z)
    )
    for shape in m.shapes:
        points = np.stack([x, y], axis=1)
        d = points_shape_distance_xy(x, y, shape, shape_edges(shape))
        assert np.array_equal(d, points_shape_distance(points, shape))
    cx, cy = sole_centres(x, y, yaw)
    assert cx.shape == x.shape and cy.shape == y.shape
    apart = soles_apart(x, y, yaw, (0.1, -0.2, 0.3), 0.04)
    assert apart.dtype == bool and apart.shape == x.shape


def test_cached_children_heuristics_equal_heuristics(setup) -> None:
    scene, planner, search, _, _, _ = setup
    stance, swing = search.stance, search.swing
    out = search.children_arrays(stance.x, stance.y, stance.yaw, stance.foot, swing)
    cx, cy, cyaw, hh = out[0], out[1], out[2], out[7]
    assert len(cx) > 0
    new_foot = "left" if stance.foot == "right" else "right"
    expected = planner.heuristics(cx, cy, cyaw, new_foot, scene.goal, search.map)
    assert np.array_equal(hh, expected)
    # the cached children equal a fresh expansion's
    fresh = search._expand(stance.x, stance.y, stance.yaw, stance.foot, swing)
    assert len(fresh) >= 7 and len(fresh[0]) >= len(cx)
    keep = np.isin(fresh[0], cx) & np.isin(fresh[1], cy)
    assert all(np.array_equal(a[keep], b) for a, b in zip(fresh[:7], out[:7], strict=True))


def test_map_without_obstacles_keeps_working() -> None:
    m = ObstacleMap((), region=(-1.0, -1.0, 1.0, 1.0))
    assert m.clearance_at(0.0, 0.0) == float(m.clearance(np.array([0.0]), np.array([0.0]))[0])
    assert m.footholds_free([0.0], [0.0], [0.0])[0]
    assert not m.swing_collisions([0.0], [0.0], [0.0], [0.0]).any()
    assert math.isfinite(m.path_heading_at((0.5, 0.0), 0.0, 0.0))
