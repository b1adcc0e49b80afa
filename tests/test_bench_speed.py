"""`lola bench`'s A* figures (scripts/bench_speed.py): each expansion timed from the
search's own clock reads."""

from __future__ import annotations

from scenes import load_scene, resolve_scene
from scripts.bench_speed import first_plan


def test_first_plan_times_every_expansion_and_reaches_the_goal():
    scene = load_scene(resolve_scene("slalom"))
    wall_s, each_s, reason = first_plan(scene)
    assert reason == "goal"  # the whole plan, not the planning unit's horizon
    assert len(each_s) > 20 and all(t > 0 for t in each_s)
    # the expansions are most of the plan's time (the rest: the map, the heuristic's field)
    assert 0.3 * wall_s < sum(each_s) <= wall_s
