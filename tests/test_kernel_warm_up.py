"""Making an A* planner compiles every planner kernel (planner.kernel_warm_up), so that no
search compiles one inside its clock: after a planner is made, plans over step-overs, posts,
a mesh and a moved obstacle add no compiled signature to any kernel."""

from __future__ import annotations

import pathlib

from planner.astar_config import AStarConfig
from planner.astar_cost_kernel import child_costs
from planner.astar_footsteps import AStarFootsteps
from planner.candidate_kernel import candidate_steps
from planner.expansion_kernel import placed_candidates, priced_children
from planner.footprint_kernels import placeable_steps, sole_collisions
from planner.footstep_plan import foothold_at
from planner.step_over_kernel import raised_swings
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"
KERNELS = (
    placeable_steps, sole_collisions, child_costs, raised_swings, placed_candidates,
    priced_children, candidate_steps,
)  # fmt: skip


def test_a_made_planner_compiles_nothing_more_while_it_searches() -> None:
    AStarFootsteps(())  # the first planner of the process warms the kernels
    compiled = [len(k.signatures) for k in KERNELS]
    assert all(n >= 1 for n in compiled), compiled
    for name in ("step_over_two_bars", "clutter", "paper_experiment", "walk_around_block"):
        scene = load_scene(SCENES / f"{name}.toml")
        for config in (AStarConfig(deterministic=True), AStarConfig()):
            planner = AStarFootsteps(scene.obstacles, config=config)
            width = planner.limits.nominal_width_m
            stance = foothold_at(scene.start, "right", width)
            swing = foothold_at(scene.start, "left", width)
            planner.plan(stance, swing, scene.goal, 30)
    assert [len(k.signatures) for k in KERNELS] == compiled
