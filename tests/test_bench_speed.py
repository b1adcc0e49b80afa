"""`lola bench`'s A* and real-time figures (scripts/bench_speed.py): each expansion timed from the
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


def test_the_real_time_factor_is_the_median_of_its_runs():
    """Each scene's factor is the median of RTF_RUNS episodes (stand-in episodes here)."""
    from scripts.bench_speed import RTF_SCENES, real_time_factors

    factors = iter([2.0, 3.5, 3.0, 1.9, 2.2, 2.1])
    seen = []

    def run(name, out_dir):
        seen.append(name)
        return {"metrics": {"real_time_factor": next(factors)}}

    lines = []
    out = real_time_factors(log=lines.append, runs=3, run=run)
    assert out == dict(zip(RTF_SCENES, [3.0, 2.1], strict=True))
    assert seen == [name for name in RTF_SCENES.values() for _ in range(3)]
    assert "(median of 2.00, 3.50, 3.00)" in lines[0]
