"""The A* planner's connectivity test (ObstacleMap.connectivity) looks only where the search
may go: it cuts the goal off where the search region is crossed, and never shuts in a
stance that lies on a route the search itself found."""

from __future__ import annotations

import numpy as np
import pytest

from planner.astar_config import AStarConfig
from planner.astar_footsteps import AStarFootsteps
from planner.astar_search import Search
from planner.connectivity import REGION_MARGIN_M
from planner.footstep_plan import FootstepLimits, foothold_at
from planner.sole_geometry import sole_centres
from scenes import load_scene, resolve_scene

LIMITS = FootstepLimits()


def feet_at(pose):
    w = LIMITS.nominal_width_m
    return foothold_at(pose, "right", w), foothold_at(pose, "left", w)


def starts(stance, swing) -> np.ndarray:
    xs, ys, yaws = (np.array([getattr(f, a) for f in (stance, swing)]) for a in ("x", "y", "yaw"))
    return np.stack(sole_centres(xs, ys, yaws), axis=1)


def test_a_bar_across_the_search_region_cuts_the_goal_off():
    scene = load_scene(resolve_scene("step_over_too_high"))
    planner = AStarFootsteps(scene.obstacles, LIMITS, AStarConfig(deterministic=True))
    stance, swing = feet_at(scene.start)
    search = Search(planner, stance, swing, scene.goal, [], 0.0)
    goal = (scene.goal.x, scene.goal.y)
    r, m = search.region, REGION_MARGIN_M
    within = (r[0] - m, r[1] - m, r[2] + m, r[3] + m)
    # the 10 m bar's ends leave a way round on the raster, outside the region
    assert search.map.connectivity.connected(starts(stance, swing), goal, 0.3)
    assert not search.map.connectivity.connected(starts(stance, swing), goal, 0.3, within=within)
    plan = planner.plan(stance, swing, scene.goal, 40)
    assert plan.reason == "unreachable" and planner.last_stats.expansions <= 200


@pytest.mark.parametrize("name", ["slalom", "paper_experiment", "walk_around_block", "clutter"])
def test_no_stance_on_a_found_route_is_shut_in(name):
    scene = load_scene(resolve_scene(name))
    planner = AStarFootsteps(scene.obstacles, LIMITS, AStarConfig(deterministic=True))
    stance, swing = feet_at(scene.start)
    plan = planner.plan(stance, swing, scene.goal, 1000)
    assert plan.reason == "goal"
    feet = {stance.foot: stance, swing.foot: swing}
    for f in plan.footholds[:-1]:
        feet[f.foot] = f  # f is the new stance, the other foot swings next
        other = feet["left" if f.foot == "right" else "right"]
        search = Search(planner, f, other, scene.goal, [], 0.0)
        r, m = search.region, REGION_MARGIN_M
        within = (r[0] - m, r[1] - m, r[2] + m, r[3] + m)
        goal = (scene.goal.x, scene.goal.y)
        assert search.map.connectivity.connected(starts(f, other), goal, 0.3, within)
