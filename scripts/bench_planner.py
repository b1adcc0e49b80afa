"""Benchmark of the A* footstep planner: a 10-step horizon in a course of 10 obstacles.

Three measurements, each printed as median and 95th percentile planning time [ms] and
expansions:

* ``horizon``: plans from >= 30 start poses along the course (stance and swing foot side
  by side) that stop at the first state 10 steps deep (``stop_at_horizon``);
* ``to goal``: the same start poses, each a first plan (fresh planner) searched to the
  goal, as the episode's first plan is;
* ``replan``: walking the course as the episode does: a plan before every step from the
  landed foot (1 cm and 0.02 rad off the plan, as localisation moves it), each searched to
  the goal with the replanning budget, the committed plan kept when the search runs out.

Run: ``python scripts/bench_planner.py [--runs N] [--deterministic]``.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import statistics
import tempfile
import time
from dataclasses import replace

import numpy as np
from tqdm import tqdm

from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.footstep_plan import FootstepLimits, foothold_at
from scenes import Pose2D, parse_scene

HORIZON_STEPS = 10

# Ten obstacles over 6 m: low bars and a pipe to step over, boxes, posts and a ball to pass.
COURSE = {
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"pose": [6.5, 0.0, 0.0], "velocity": 0.3},
    "obstacles": [
        {"name": "bar1", "shape": "box", "size": [0.06, 1.0, 0.08], "pos": [1.0, 0.0, 0.04]},
        {"name": "crate", "shape": "box", "size": [0.4, 0.5, 0.6], "pos": [1.8, 0.35, 0.3]},
        {
            "name": "post1",
            "shape": "cylinder",
            "radius": 0.08,
            "length": 1.0,
            "pos": [2.2, -0.5, 0.5],
        },
        {
            "name": "pipe",
            "shape": "cylinder",
            "radius": 0.04,
            "length": 1.2,
            "axis": [0.0, 1.0, 0.0],
            "pos": [2.9, 0.0, 0.04],
        },
        {"name": "ball", "shape": "sphere", "radius": 0.15, "pos": [3.4, 0.5, 0.15]},
        {
            "name": "tall_box",
            "shape": "box",
            "size": [0.3, 0.6, 1.2],
            "pos": [3.9, -0.2, 0.6],
            "yaw": 0.3,
        },
        {
            "name": "post2",
            "shape": "cylinder",
            "radius": 0.06,
            "length": 1.2,
            "pos": [4.4, 0.6, 0.6],
        },
        {"name": "bar2", "shape": "box", "size": [0.1, 1.2, 0.11], "pos": [4.9, 0.0, 0.055]},
        {
            "name": "log",
            "shape": "capsule",
            "radius": 0.05,
            "length": 0.6,
            "axis": [1.0, 0.0, 0.0],
            "pos": [5.5, -0.5, 0.05],
        },
        {"name": "crate2", "shape": "box", "size": [0.3, 0.3, 0.4], "pos": [5.9, 0.45, 0.2]},
    ],
}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )


def _stats(name: str, times_ms: list[float], expansions: list[int], reasons: dict) -> None:
    print(
        f"{name}: planning time [ms] median {statistics.median(times_ms):.1f}, 95th percentile "
        f"{float(np.percentile(times_ms, 95)):.1f}, max {max(times_ms):.1f}; expansions "
        f"median {statistics.median(expansions):.0f}, 95th percentile "
        f"{float(np.percentile(expansions, 95)):.0f}; {len(times_ms)} plans; {reasons}"
    )


def _timed_plan(planner, stance, swing, goal, steps, out) -> object:
    t0 = time.perf_counter()
    plan = planner.plan(stance, swing, goal, steps)
    out[0].append(1e3 * (time.perf_counter() - t0))
    out[1].append(planner.last_stats.expansions)
    key = plan.reason + (" (committed)" if planner.last_stats.committed else "")
    out[2][key] = out[2].get(key, 0) + 1
    return plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="start poses (>= 30)")
    parser.add_argument("--goal-runs", type=int, default=10, help="start poses to the goal")
    parser.add_argument("--deterministic", action="store_true", help="expansion limit only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        scene = parse_scene(COURSE, source="bench", folder=pathlib.Path(folder))
    limits = FootstepLimits()
    base = replace(AStarConfig(), deterministic=args.deterministic)
    # horizon plans: each with the replanning budget (1500 expansions / 0.3 s)
    horizon_config = replace(
        base,
        stop_at_horizon=True,
        first_plan_expansions=base.max_expansions,
        first_plan_time_s=base.max_time_s,
    )
    planner = AStarFootsteps(scene.obstacles, limits, horizon_config)
    # Start poses along the course: free stances between 0 and 5.5 m, some off-centre.
    rng = np.random.default_rng(0)
    starts = []
    while len(starts) < args.runs:
        pose = Pose2D(rng.uniform(0.0, 5.5), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3))
        feet = [foothold_at(pose, foot, limits.nominal_width_m) for foot in ("right", "left")]
        obstacle_map = planner.obstacle_map((-1.0, -2.0, 8.0, 2.0))
        if all(obstacle_map.footholds_free(f.x, f.y, f.yaw)[0] for f in feet):
            starts.append(feet)
    print(f"machine: {machine()}")
    print(
        f"course: {len(scene.obstacles)} obstacles, goal {scene.goal.x:g} m ahead; "
        f"deterministic={args.deterministic}"
    )
    planner.plan(*starts[0], scene.goal, HORIZON_STEPS)  # warm-up (distance field, caches)
    out = ([], [], {})
    for stance, swing in tqdm(starts, desc="horizon", leave=False):
        planner.forget_plan()
        _timed_plan(planner, stance, swing, scene.goal, HORIZON_STEPS, out)
    _stats(f"horizon ({HORIZON_STEPS} steps)", *out)
    out = ([], [], {})
    for stance, swing in tqdm(starts[: args.goal_runs], desc="to goal", leave=False):
        planner = AStarFootsteps(scene.obstacles, limits, base)
        _timed_plan(planner, stance, swing, scene.goal, HORIZON_STEPS, out)
    _stats("to goal (first plan)", *out)
    out = ([], [], {})
    planner = AStarFootsteps(scene.obstacles, limits, base)
    stance, swing = (
        foothold_at(scene.start, "right", limits.nominal_width_m),
        foothold_at(scene.start, "left", limits.nominal_width_m),
    )
    first = _timed_plan(planner, stance, swing, scene.goal, HORIZON_STEPS, ([], [], {}))
    plan, steps = first, 0
    with tqdm(total=60, desc="replan", leave=False) as bar:
        while plan.footholds and steps < 60:
            f = plan.footholds[0]
            landed = replace(f, x=f.x + 0.01, y=f.y - 0.005, yaw=f.yaw + 0.02)
            stance, swing = landed, stance
            plan = _timed_plan(planner, stance, swing, scene.goal, HORIZON_STEPS, out)
            steps += 1
            bar.update()
    _stats(f"replan (walking the course, {steps} steps)", *out)


if __name__ == "__main__":
    main()
