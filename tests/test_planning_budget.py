"""A walking step's planning ends inside its budget (sim/planning_budget.py), with injected
clocks: a fake one for the search's time limit and the reserve, a slowed real one for an
episode in which every phase (search, pattern, prediction, replans) takes longer."""

from __future__ import annotations

import statistics
import time

import pytest

from optimizer.budget import CostRecord, WallClockBudget
from optimizer.step_optimizer import StepOptimizerConfig
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.footstep_plan import foothold_at
from scenes import Pose2D, load_scene, parse_scene, resolve_scene
from sim.episode import EpisodeOptions, run_episode
from sim.episode_setup import set_up_episode
from sim.planning_budget import NO_TIME_TO_SEARCH, PlanningBudget
from sim.step_planning import plan_step
from sim.summary import EpisodeTrace

WIDTH = 0.19
#: How many times slower every phase of the planning seems in the episode test: the
#: searches are cut by their limits and a descent (4 predictions) still fits in most steps.
SLOWER = 2.5


class ReadClock:
    """A fake clock that advances `dt` at every read (a search reads it once per
    expansion, so its time counts expansions)."""

    def __init__(self, dt: float) -> None:
        self.dt, self.t = dt, 0.0

    def __call__(self) -> float:
        self.t += self.dt
        return self.t


class SlowedClock:
    """Real time run `factor` times faster: every phase seems `factor` times slower."""

    def __init__(self, factor: float) -> None:
        self.factor, self.t0 = factor, time.perf_counter()

    def __call__(self) -> float:
        return self.factor * (time.perf_counter() - self.t0)


def slalom_planner(clock) -> tuple[AStarFootsteps, tuple]:
    scene = load_scene(resolve_scene("slalom"))
    planner = AStarFootsteps(scene.obstacles, config=AStarConfig(), clock=clock)
    start = Pose2D(0.0, 0.0, 0.0)
    feet = (foothold_at(start, "right", WIDTH), foothold_at(start, "left", WIDTH))
    return planner, (*feet, scene.goal)


def test_the_search_stops_at_its_time_limit_and_not_before():
    unlimited, args = slalom_planner(ReadClock(1e-3))
    plan = unlimited.plan(*args, 40)
    assert plan.reason == "goal"
    full = unlimited.last_stats.expansions
    assert full > 50
    limited, args = slalom_planner(ReadClock(1e-3))
    plan = limited.plan(*args, 40, time_limit_s=0.02)
    # one clock read per expansion after the first few reads of the set-up
    assert plan.reason == "limit"
    assert 5 <= limited.last_stats.expansions <= 20
    # a limit longer than the configured one changes nothing
    longer, args = slalom_planner(ReadClock(1e-3))
    longer.plan(*args, 40, time_limit_s=1e9)
    assert longer.last_stats.expansions == full


def test_the_search_limit_keeps_room_for_the_pattern_predictions_and_finish():
    clock = ReadClock(0.0)
    costs = CostRecord()
    budget = PlanningBudget(clock, 0.7, costs)
    assert budget.search_limit_s(0.0, 0.7, 1) == pytest.approx(0.7)  # nothing measured yet
    costs.add(0.05)
    budget.pattern.add(0.02)
    budget.finish.add(0.01)
    clock.t = 0.1  # 0.1 s since the planning began
    margin = costs.margin
    expected = 0.7 - 0.1 - margin * (0.02 + 2 * 0.05 + 0.01)
    assert budget.search_limit_s(0.0, 0.7, 2) == pytest.approx(expected)
    clock.t = 0.69
    assert budget.search_limit_s(0.0, 0.7, 1) == 0.0  # never negative
    # what a search took beyond its limit is reserved as the pattern's
    budget.planned(plan_time_s=0.5, search_time_s=0.45, limit_s=0.3)
    assert budget.pattern.worst_s() == pytest.approx(margin * 0.2)
    # a costly prediction (a step over) stays reserved after many cheap ones
    costs.add(0.2)
    for _ in range(100):
        costs.add(0.01)
    clock.t = 0.0
    assert budget.reserve_s(1) == pytest.approx(margin * (0.2 + 0.2 + 0.01))


def test_a_walking_step_without_time_to_search_stops_and_does_not_end_the_episode(tmp_path):
    options = EpisodeOptions(out_dir=tmp_path, progress=False, record=False)
    setup = set_up_episode(course(tmp_path), options)
    setup.planning_budget.shortest_step_s = 1e-6  # no time left for any search
    trace = EpisodeTrace()
    plan, _ = plan_step(setup, trace, setup.initial_state, "left", setup.scene.goal, 1)
    assert plan.is_stop and plan.footsteps.reason == NO_TIME_TO_SEARCH
    # standing, the search has its own limits and finds the step
    plan, _ = plan_step(setup, trace, setup.initial_state, "left", setup.scene.goal, 1, True)
    assert not plan.is_stop


def test_the_wall_clock_budget_plans_with_the_slowest_cost_of_the_step():
    clock = ReadClock(0.0)
    costs = CostRecord(window=3)
    for seconds in (0.2, 0.1, 0.1, 0.1):  # earlier steps: the 0.2 s one left the window
        costs.add(seconds)
    budget = WallClockBudget(1.0, clock, costs=costs, reserve_s=0.1)
    # before its first integration the step plans with the episode's recent costs
    assert budget.integration_cost_s() == pytest.approx(costs.margin * 0.1)
    for seconds in (0.1, 0.3, 0.1):
        budget.charge(1, seconds)
    # then with its own slowest
    assert budget.integration_cost_s() == pytest.approx(costs.margin * 0.3)
    clock.t = 0.9 - costs.margin * 0.3 + 1e-9  # the 0.3 s call would end after 0.9 s
    assert not budget.allows(1)
    clock.t -= 2e-9
    assert budget.allows(1)
    assert budget.allows_extra(0.0, 1) and not budget.allows_extra(1e-8, 1)
    budget.charge(2, 0.2)  # a gradient of two integrations: 0.1 s each
    assert budget.integration_cost_s() == pytest.approx(costs.margin * 0.3)


def course(tmp_path):
    """A bar to step over (the A* search, step-over predictions) then a post to walk around."""
    data = {
        "seed": 0,
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"pose": [2.4, 0.0, 0.0], "velocity": 0.35},
        "obstacles": [
            {"shape": "box", "size": [0.06, 3.0, 0.08], "pos": [0.9, 0.0, 0.04]},
            {"shape": "cylinder", "radius": 0.08, "length": 1.2, "pos": [1.7, 0.05, 0.6]},
        ],
    }
    return parse_scene(data, source="budget_course", folder=tmp_path)


def test_the_episode_clock_times_the_search_the_pattern_and_the_optimisation(tmp_path):
    clock = SlowedClock(1.0)
    options = EpisodeOptions(out_dir=tmp_path, progress=False, record=False, clock=clock)
    setup = set_up_episode(course(tmp_path), options)
    assert setup.footsteps.clock is clock and setup.unit.clock is clock
    assert setup.step_optimizer.clock is clock and setup.planning_budget.clock is clock
    budget = setup.step_optimizer.budget(0.7, clock())
    assert budget.clock is clock
    assert budget.costs is setup.planning_budget.integration_costs


@pytest.mark.episode
def test_no_walking_step_overruns_its_budget_when_every_phase_is_slower(tmp_path):
    clock = SlowedClock(SLOWER)
    options = EpisodeOptions(
        out_dir=tmp_path / "slow",
        progress=False,
        record=False,
        optimizer=StepOptimizerConfig(),  # wall-clock budgets
        clock=clock,
    )
    s = run_episode(course(tmp_path), options).summary
    assert s["stop_reason"] == "goal" and not s["collisions"]
    walking = [st for st in s["steps"] + s["rejected_steps"] if not st["standing"]]
    assert len(walking) >= 6
    worst = max(st["plan_time_s"] / st["budget_s"] for st in walking)
    steps = [(st["index"], st["plan_time_s"], st["budget_s"], st.get("replans")) for st in walking]
    assert worst <= 1.0, (worst, steps)
    assert s["metrics"]["budget_overruns"] == 0
    # the budgets bind: most steps' planning fills more than half of its budget
    assert statistics.median(st["plan_time_s"] / st["budget_s"] for st in walking) > 0.5
    # the standing first plan has its own budget and is marked
    assert s["steps"][0]["standing"]


def test_a_search_that_runs_out_is_not_walked_and_standing_it_ends_search_limit(tmp_path):
    """Walking, a search that runs out (here: one expansion) stops the robot to search on
    standing with the first plan's bound; a standing search that runs out is the stop that
    ends the episode `search_limit`, not `unreachable`."""
    from dataclasses import replace

    from sim.planning_budget import SEARCH_RAN_OUT

    options = EpisodeOptions(out_dir=tmp_path, progress=False, record=False, optimizer=None)
    setup = set_up_episode(course(tmp_path), options)
    planner = setup.footsteps
    planner.config = replace(planner.config, max_expansions=1, first_plan_expansions=1)
    trace = EpisodeTrace()
    goal = setup.scene.goal
    plan, _ = plan_step(setup, trace, setup.initial_state, "left", goal, 1)
    assert plan.is_stop and plan.footsteps.reason == SEARCH_RAN_OUT
    assert planner.last_stats.reason == "limit" and planner.last_stats.expansions == 1
    # standing, the search has the first plan's bound (max_expansions is still 1)
    planner.config = replace(planner.config, first_plan_expansions=6000)
    plan, _ = plan_step(setup, trace, setup.initial_state, "left", goal, 1, True)
    assert not plan.is_stop and planner.last_stats.reason in ("goal", "horizon")
    assert planner.last_stats.expansions > 1
    # a standing search that runs out of that bound: the stop that ends search_limit
    planner.forget_plan()
    planner.config = replace(planner.config, first_plan_expansions=1)
    plan, _ = plan_step(setup, trace, setup.initial_state, "left", goal, 1, True)
    assert plan.is_stop and plan.footsteps.reason == "limit"
