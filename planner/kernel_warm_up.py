"""Compile the A* planner's numba kernels once per process, before any search's clock runs.

numba compiles a kernel on its first call (about 15 s for all of them on this project's
2-core machine, then seconds to load them from its cache under ``planner/__pycache__``).
Inside a search that time would count against the search's limits: a real-time first plan
(10 s) could run out and end an episode ``search_limit``. So every
:class:`~planner.astar_footsteps.AStarFootsteps` calls :func:`warm_kernels` when it is
made: a small search over a low bar, a post and a lying pipe calls every kernel with the
argument types the planner uses (``tests/test_kernel_warm_up.py`` checks that a search
compiles nothing more).
"""

from __future__ import annotations

from pathlib import Path

_warm = False

#: The warm-up course: a bar to step over, a post and a pipe to walk around.
_COURSE = {
    "seed": 0,
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"pose": [1.6, 0.0, 0.0], "velocity": 0.35},
    "obstacles": [
        {"shape": "box", "size": [0.06, 2.0, 0.06], "pos": [0.5, 0.0, 0.03]},
        {"shape": "cylinder", "radius": 0.06, "length": 1.2, "pos": [1.2, 0.5, 0.6]},
        {"shape": "capsule", "radius": 0.04, "length": 0.6, "pos": [1.2, -0.6, 0.04],
         "axis": [1.0, 0.0, 0.0]},
    ],
}  # fmt: skip


def warm_kernels(planner_type) -> None:
    """Call every planner kernel once (this process's first call compiles or loads it),
    through a planner of ``planner_type`` (:class:`~planner.astar_footsteps.AStarFootsteps`,
    which calls this when it is made)."""
    global _warm
    if _warm:
        return
    _warm = True
    from planner.astar_config import AStarConfig
    from planner.footstep_plan import foothold_at
    from scenes import parse_scene

    scene = parse_scene(_COURSE, source="kernel warm-up", folder=Path("."))
    config = AStarConfig(deterministic=True, first_plan_expansions=60)
    planner = planner_type(scene.obstacles, config=config)
    width = planner.limits.nominal_width_m
    stance, swing = (
        foothold_at(scene.start, "right", width),
        foothold_at(scene.start, "left", width),
    )
    planner.plan(stance, swing, scene.goal, 10)
    obstacle_map = planner.obstacle_map((-1.0, -1.0, 2.0, 1.0))
    obstacle_map.footholds_free([0.5], [0.0], [0.0])
    obstacle_map.swing_collisions([0.5], [0.0], [0.0], [0.05])


__all__ = ["warm_kernels"]
