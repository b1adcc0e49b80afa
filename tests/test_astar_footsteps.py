"""A* footstep planner, foothold validity and step-over limits (planner.astar_footsteps)."""

from __future__ import annotations

import heapq
import math
from dataclasses import replace

import numpy as np
import pytest

from planner import step_over
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.foothold_validity import (
    FOOT_GAP_M,
    FOOTHOLD_COLUMN_HEIGHT_M,
    SOLE_HALF_LENGTH_M,
    SOLE_HALF_WIDTH_M,
    ObstacleMap,
    obstacle_shape,
    rectangles_shape_distance,
    sole_centres,
    sole_polygon,
    soles_apart,
)
from planner.footstep_plan import (
    Foothold,
    FootstepLimits,
    foothold_at,
    goal_reached,
    other_foot,
    step_in_stance_frame,
    step_is_reachable,
)
from planner.swing_parameters import NOMINAL_DZ_M, SwingParameters
from scenes import Obstacle, Pose2D, parse_scene

LIMITS = FootstepLimits()
WIDTH = LIMITS.nominal_width_m
DETERMINISTIC = AStarConfig(deterministic=True)


def make_scene(tmp_path, obstacles, start=(0.0, 0.0, 0.0), goal=(3.0, 0.0, 0.0)):
    data = {
        "start": {"pose": list(start)},
        "goal": {"pose": list(goal), "velocity": 0.3},
        "obstacles": obstacles,
    }
    return parse_scene(data, source="t", folder=tmp_path)


def start_feet(pose: Pose2D) -> tuple[Foothold, Foothold]:
    """(stance, swing): the right foot stands, the left one steps first."""
    return foothold_at(pose, "right", WIDTH), foothold_at(pose, "left", WIDTH)


def box(pos_xy, size, yaw=0.0, name=None):
    entry = {
        "shape": "box",
        "size": list(size),
        "pos": [pos_xy[0], pos_xy[1], 0.5 * size[2]],
        "yaw": yaw,
    }
    if name:
        entry["name"] = name
    return entry


def check_plan(planner: AStarFootsteps, stance: Foothold, swing: Foothold, plan, obstacles):
    """Every foothold on free floor (sole prism vs every obstacle) and every step reachable."""
    previous = {stance.foot: stance, swing.foot: swing}
    for index, f in enumerate(plan.footholds):
        polygon = sole_polygon(f.x, f.y, f.yaw)
        for o in obstacles:
            assert not o.intersects_vertical_prism(polygon, 0.0, FOOTHOLD_COLUMN_HEIGHT_M), (
                f"foothold {index} {f} overlaps {o.name}"
            )
        stance_now = previous[other_foot(f.foot)]
        gap = soles_gap_m(stance_now, f)
        assert gap >= FOOT_GAP_M - 1e-9, f"foothold {index} {f} {gap:.3f} m from the stance"
        over = f.swing is not None and f.swing.raised
        assert f.step_over == over  # a raised swing is a step-over, and only it
        reach = planner.step_over_limits if over else planner.limits
        ok, why = step_is_reachable(stance_now, f, reach)
        assert ok, f"step {index} to {f}: {why}"
        previous[f.foot] = f


def soles_gap_m(a: Foothold, b: Foothold) -> float:
    """Exact horizontal distance between two soles (the obstacle-footprint routine)."""
    centre = sole_centres(np.array([a.x]), np.array([a.y]), np.array([a.yaw]))
    sole = obstacle_shape(
        Obstacle(
            name="sole",
            shape="box",
            pos=(float(centre[0][0]), float(centre[1][0]), 0.05),
            size=(2 * SOLE_HALF_LENGTH_M, 2 * SOLE_HALF_WIDTH_M, 0.1),
            yaw=a.yaw,
        )
    )
    cx, cy = sole_centres(np.array([b.x]), np.array([b.y]), np.array([b.yaw]))
    d = rectangles_shape_distance(
        cx, cy, np.array([b.yaw]), SOLE_HALF_LENGTH_M, SOLE_HALF_WIDTH_M, sole
    )
    return float(d[0])


def test_soles_apart_against_the_exact_distance() -> None:
    """The separating-axis test never calls soles closer than the gap apart, and calls
    every pair apart that is farther than the gap times sqrt(2) (its square corners)."""
    rng = np.random.default_rng(3)
    stance = Foothold("right", 0.2, -0.1, 0.0, 0.4)
    n = 3000
    x = stance.x + rng.uniform(-0.5, 0.5, n)
    y = stance.y + rng.uniform(-0.5, 0.5, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    gap = 0.025
    apart = soles_apart(x, y, yaw, (stance.x, stance.y, stance.yaw), gap)
    exact = np.array(
        [
            soles_gap_m(stance, Foothold("left", a, b, 0.0, c))
            for a, b, c in zip(x, y, yaw, strict=True)
        ]
    )
    assert not np.any(apart & (exact < gap - 1e-12))
    assert np.all(apart[exact > math.sqrt(2.0) * gap + 1e-12])
    assert 100 < apart.sum() < n - 100  # both outcomes are exercised


# --------------------------------------------------------------------------------------
# Step-over limits from the kinematics


def test_step_over_limits_follow_from_the_robot_model() -> None:
    limits = step_over.derive_step_over_limits()
    assert limits.walking_hip_height_m == pytest.approx(step_over.WALKING_HIP_HEIGHT_M, abs=1e-3)
    assert limits.max_swing_sole_height_m == pytest.approx(
        step_over.MAX_SWING_SOLE_HEIGHT_M, abs=1e-3
    )
    assert limits.max_step_length_kinematic_m == pytest.approx(
        step_over.MAX_STEP_LENGTH_KINEMATIC_M, abs=1e-3
    )
    assert limits.max_step_over_height_m == pytest.approx(
        step_over.MAX_STEP_OVER_HEIGHT_M, abs=1e-3
    )
    assert limits.max_step_over_depth_m == pytest.approx(step_over.MAX_STEP_OVER_DEPTH_M, abs=1e-3)
    assert limits.max_walked_step_length_m == pytest.approx(
        step_over.MAX_DYNAMIC_STEP_OVER_LENGTH_M, abs=1e-3
    )
    # the walked step is shorter than the static straight-knee one, longer than a walking step
    assert 0.4 < limits.max_walked_step_length_m < limits.max_step_length_kinematic_m
    # A 0.11 m bar (the paper's) can be stepped over; a 1 m wall cannot.
    assert 0.11 < step_over.MAX_STEP_OVER_HEIGHT_M < 1.0


def test_sole_geometry_matches_the_mjcf() -> None:
    mujoco = pytest.importorskip("mujoco")
    from robot.model import load_model

    model = load_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    foot = model.geom("left_foot")
    toe = model.geom("left_toe")
    sole = model.site("left_sole")
    # In the foot body frame (x forward) with all joints zero.
    back = foot.pos[0] - foot.size[0] - sole.pos[0]
    toe_body = model.body("left_toe").pos
    front = toe_body[0] + toe.pos[0] + toe.size[0] - sole.pos[0]
    assert -back == pytest.approx(step_over.SOLE_BACK_M)
    assert front == pytest.approx(step_over.SOLE_FRONT_M)
    assert 2 * foot.size[1] == pytest.approx(step_over.SOLE_WIDTH_M)


def test_batched_step_over_design_matches_the_single_one() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        length = rng.uniform(0.2, 1.0)
        m = int(rng.integers(1, 3))
        starts = rng.uniform(0.1, length, m)
        ends = starts + rng.uniform(0.02, 0.3, m)
        tops = rng.uniform(0.02, 0.2, m)
        single = step_over.design_step_over(length, list(zip(starts, ends, tops, strict=True)))
        ok, dz, dy = step_over.design_step_over_batch(
            np.array([length]), starts[None], ends[None], tops[None], np.ones((1, m), bool)
        )
        assert (single is not None) == bool(ok[0])
        if single is not None:
            assert dz[0] == pytest.approx(single.dz_m) and dy[0] == pytest.approx(single.dy_m)


# --------------------------------------------------------------------------------------
# Foothold validity


def test_foothold_check_agrees_with_the_scene_footprints() -> None:
    rng = np.random.default_rng(0)
    for _ in range(400):
        kind = rng.integers(4)
        pos = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0.1)
        if kind == 0:
            o = Obstacle(
                "o", "box", pos, yaw=rng.uniform(-3, 3), size=tuple(rng.uniform(0.02, 0.5, 3))
            )
        elif kind == 1:
            o = Obstacle("o", "sphere", pos, radius=rng.uniform(0.02, 0.3))
        elif kind == 2:
            o = Obstacle(
                "o",
                "capsule",
                pos,
                radius=rng.uniform(0.02, 0.2),
                length=rng.uniform(0.05, 0.6),
                axis=tuple(rng.normal(size=3)),
            )
        else:
            o = Obstacle(
                "o",
                "cylinder",
                pos,
                radius=rng.uniform(0.02, 0.2),
                length=rng.uniform(0.05, 0.6),
                axis=tuple(rng.normal(size=3)),
            )
        obstacle_map = ObstacleMap([o], sole_margin_m=1e-7)
        x, y, yaw = rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)
        blocked = not obstacle_map.footholds_free(x, y, yaw)[0]
        assert blocked == o.footprint_overlaps(sole_polygon(x, y, yaw))


def test_a_high_bar_blocks_the_swing_but_not_the_foothold() -> None:
    bar = Obstacle("bar", "box", (0.0, 0.0, 0.6), size=(0.1, 1.0, 0.1))
    obstacle_map = ObstacleMap([bar])
    assert obstacle_map.footholds_free(-0.05, 0.0, 0.0)[0]
    assert obstacle_map.swing_collisions([-0.05], [0.0], [0.0], [0.1]).any()
    assert not obstacle_map.swing_collisions([-0.05], [0.0], [0.0], [0.0]).any()


# --------------------------------------------------------------------------------------
# Search


def dijkstra_cost(planner: AStarFootsteps, stance, swing, goal, region) -> float:
    """Brute-force Dijkstra over planner.successors, states keyed exactly (1e-6)."""

    def key(f: Foothold, closes: bool) -> tuple:
        return (f.foot, round(f.x, 6), round(f.y, 6), round(f.yaw, 6), closes)

    heap = [(0.0, 0, stance, swing, False)]
    done = set()
    counter = 1
    while heap:
        g, _, here, lift, closes = heapq.heappop(heap)
        k = key(here, closes)
        if k in done:
            continue
        done.add(k)
        if closes:
            return g
        for step in planner.successors(here, lift, goal):
            f = step.foothold
            if not (region[0] <= f.x <= region[2] and region[1] <= f.y <= region[3]):
                continue
            if key(f, step.closes_at_goal) not in done:
                heapq.heappush(heap, (g + step.cost, counter, f, here, step.closes_at_goal))
                counter += 1
    return math.inf


def test_astar_cost_equals_brute_force_dijkstra(tmp_path) -> None:
    # A lattice: no turns, two widths, three lengths; a block forces a side step.
    scene = make_scene(tmp_path, [box((0.45, 0.0), (0.1, 0.3, 0.5))], goal=(0.9, 0.0, 0.0))
    config = AStarConfig(
        forward_m=(0.0, 0.15, 0.3),
        width_offsets_m=(0.0, 0.1),
        turns_rad=(0.0,),
        step_over_forward_m=(),
        # the lattice only: the path-following extra action turns the feet, and then the
        # swing-past-stance check depends on the lift-off, which the state does not hold
        nominal_actions=False,
        heuristic_weight=1.0,
        grid_heuristic=False,
        stop_at_horizon=False,
        deterministic=True,
        max_expansions=20000,
        first_plan_expansions=20000,
        search_padding_m=0.8,
    )
    planner = AStarFootsteps(scene.obstacles, LIMITS, config)
    stance, swing = start_feet(scene.start)
    plan = planner.plan(stance, swing, scene.goal, 50)
    assert plan.reached_goal
    # Same search area as the planner's.
    xs = [stance.x, swing.x, scene.goal.x] + [o.pos[0] for o in scene.obstacles]
    ys = [stance.y, swing.y, scene.goal.y] + [o.pos[1] for o in scene.obstacles]
    pad = config.search_padding_m
    region = (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)
    expected = dijkstra_cost(planner, stance, swing, scene.goal, region)
    assert planner.last_stats.cost == pytest.approx(expected, abs=1e-9)
    # The heuristic never overestimates along the optimal path.
    path = [stance, *plan.footholds]
    remaining = planner.last_stats.cost
    for i, f in enumerate(path[:-1]):
        assert planner.heuristic(f, scene.goal) <= remaining + 1e-9
        lift = swing if i == 0 else path[i - 1]
        step = next(
            s
            for s in planner.successors(f, lift, scene.goal)
            if math.hypot(s.foothold.x - path[i + 1].x, s.foothold.y - path[i + 1].y) < 1e-9
        )
        remaining -= step.cost


def random_course(rng, tmp_path, n_obstacles: int):
    obstacles = []
    shapes = ("box", "cylinder", "sphere", "capsule")
    for k in range(n_obstacles):
        shape = shapes[int(rng.integers(len(shapes)))]
        x, y = rng.uniform(0.7, 3.3), rng.uniform(-1.0, 1.0)
        if shape == "box":
            size = [rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.6), rng.uniform(0.05, 1.0)]
            entry = box((x, y), size, yaw=rng.uniform(-1.5, 1.5))
        elif shape == "cylinder":
            length = rng.uniform(0.05, 1.0)
            entry = {
                "shape": "cylinder",
                "radius": rng.uniform(0.03, 0.2),
                "length": length,
                "pos": [x, y, 0.5 * length],
            }
        elif shape == "sphere":
            r = rng.uniform(0.03, 0.2)
            entry = {"shape": "sphere", "radius": r, "pos": [x, y, r]}
        else:
            r = rng.uniform(0.03, 0.08)
            entry = {
                "shape": "capsule",
                "radius": r,
                "length": rng.uniform(0.1, 0.6),
                "axis": [math.cos(a := rng.uniform(0, math.pi)), math.sin(a), 0.0],
                "pos": [x, y, r],
            }
        entry["name"] = f"o{k}"
        obstacles.append(entry)
    return make_scene(
        tmp_path, obstacles, goal=(4.0, rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5))
    )


def test_random_courses_footholds_free_and_reachable(tmp_path) -> None:
    rng = np.random.default_rng(7)
    reached = 0
    config = replace(DETERMINISTIC, max_expansions=600, first_plan_expansions=600)
    for _ in range(50):
        scene = random_course(rng, tmp_path, int(rng.integers(3, 9)))
        planner = AStarFootsteps(scene.obstacles, LIMITS, config)
        stance, swing = start_feet(scene.start)
        plan = planner.plan(stance, swing, scene.goal, 40)
        check_plan(planner, stance, swing, plan, scene.obstacles)
        assert all(f.swing is None or f.swing.raised for f in plan.footholds)
        reached += plan.reached_goal
        if plan.reached_goal:
            assert goal_reached(plan.footholds[-1], plan.footholds[-2], scene.goal)
    assert reached >= 35  # the others ran into the expansion limit (checked all the same)


def test_low_bar_is_stepped_over(tmp_path) -> None:
    for height in (0.06, 0.1):
        scene = make_scene(tmp_path, [box((1.5, 0.0), (0.05, 3.0, height), name="bar")])
        planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
        stance, swing = start_feet(scene.start)
        plan = planner.plan(stance, swing, scene.goal, 30)
        assert plan.reached_goal
        check_plan(planner, stance, swing, plan, scene.obstacles)
        feet = {stance.foot: stance, swing.foot: swing}
        over = []
        for f in plan.footholds:
            lift = feet[f.foot]
            if f.swing is not None and f.swing.dz_m > NOMINAL_DZ_M:
                assert lift.x + step_over.SOLE_FRONT_M < 1.475 < 1.525 < f.x - step_over.SOLE_BACK_M
                assert f.step_over and f.swing.dz_m >= height + step_over.STEP_OVER_CLEARANCE_M
                over.append(f.foot)
            feet[f.foot] = f
        assert sorted(over) == ["left", "right"]  # both feet cross the bar, raised


def test_tall_wall_is_walked_around(tmp_path) -> None:
    scene = make_scene(tmp_path, [box((1.5, -0.4), (0.1, 2.0, 1.0), name="wall")])  # gap at y > 0.6
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    plan = planner.plan(stance, swing, scene.goal, 40)
    assert plan.reached_goal
    check_plan(planner, stance, swing, plan, scene.obstacles)
    assert all(f.swing is None and not f.step_over for f in plan.footholds)
    crossing = [f for f in plan.footholds if 1.2 < f.x < 1.8]
    assert crossing and all(f.y > 0.6 for f in crossing)


def test_goal_in_closed_ring_is_unreachable(tmp_path) -> None:
    walls = []
    for k, (x, y, sx, sy) in enumerate(
        [(3.0, 0.8, 1.7, 0.1), (3.0, -0.8, 1.7, 0.1), (2.2, 0.0, 0.1, 1.7), (3.8, 0.0, 0.1, 1.7)]
    ):
        walls.append(box((x, y), (sx, sy, 1.0), name=f"wall{k}"))
    scene = make_scene(tmp_path, walls)
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    plan = planner.plan(stance, swing, scene.goal, 20)
    assert not plan.reached_goal and plan.reason == "unreachable"
    check_plan(planner, stance, swing, plan, scene.obstacles)


def test_deterministic_mode_gives_the_same_plan(tmp_path) -> None:
    scene = random_course(np.random.default_rng(11), tmp_path, 8)
    stance, swing = start_feet(scene.start)
    plans = [
        AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC).plan(stance, swing, scene.goal, 10)
        for _ in range(2)
    ]
    assert plans[0] == plans[1]


def test_moved_obstacle_changes_the_plan(tmp_path) -> None:
    scene = make_scene(tmp_path, [box((1.5, 2.0), (0.4, 0.4, 1.0), name="crate")])
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    before = planner.plan(stance, swing, scene.goal, 20)
    moved = replace(scene.obstacles[0], pos=(1.5, 0.0, 0.5))
    before_overlaps = any(
        moved.intersects_vertical_prism(sole_polygon(f.x, f.y, f.yaw), 0.0, 0.5)
        for f in before.footholds
    )
    planner.update_obstacles([moved])
    after = planner.plan(stance, swing, scene.goal, 20)
    assert before_overlaps and after.footholds != before.footholds
    check_plan(planner, stance, swing, after, [moved])


def test_excluded_foothold_is_avoided(tmp_path) -> None:
    scene = make_scene(tmp_path, [])
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    first = planner.plan(stance, swing, scene.goal, 5).footholds[0]
    again = planner.plan(stance, swing, scene.goal, 5, excluded=[(stance, first)]).footholds[0]
    assert (
        math.hypot(again.x - first.x, again.y - first.y) > 0.03 or abs(again.yaw - first.yaw) > 0.1
    )
    planner.exclude(first)
    assert planner.plan(stance, swing, scene.goal, 5).footholds[0] == again
    planner.clear_exclusions()
    assert planner.plan(stance, swing, scene.goal, 5).footholds[0] == first


def test_free_space_plan_like_the_generator(tmp_path) -> None:
    scene = make_scene(tmp_path, [], goal=(2.0, 0.5, 0.3))
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    plan = planner.plan(stance, swing, scene.goal, 30)
    assert plan.reached_goal and plan.reason == "goal"
    check_plan(planner, stance, swing, plan, ())
    last, closing = plan.footholds[-2], plan.footholds[-1]
    forward, left, dyaw = step_in_stance_frame(last, closing)
    assert abs(forward) < 1e-6 and abs(abs(left) - WIDTH) < 1e-6 and abs(dyaw) < 1e-6
    # Standing at the goal: nothing to do; max_steps cuts the plan.
    goal_feet = (foothold_at(scene.goal, "right", WIDTH), foothold_at(scene.goal, "left", WIDTH))
    assert planner.plan(*goal_feet, scene.goal, 5).footholds == ()
    cut = planner.plan(stance, swing, scene.goal, 3)
    assert len(cut.footholds) == 3 and cut.reason == "horizon" and not cut.reached_goal
    # the cut plan still knows how many steps the goal is away (the progress bar's total)
    assert plan.steps_to_goal == len(plan.footholds) == cut.steps_to_goal


# --------------------------------------------------------------------------------------
# Plan quality while replanning before every step (as the episode does)


def replan_episode(planner: AStarFootsteps, stance, swing, goal, steps: int = 40):
    """The first foothold of a 10-step plan from each stance, as the walking controller
    executes them: [(foothold, (dz, dy)), ...] until the robot stands at the goal."""
    executed = []
    for _ in range(steps):
        plan = planner.plan(stance, swing, goal, 10)
        if not plan.footholds:
            assert plan.reached_goal
            return executed
        swing_now = plan.footholds[0].swing or SwingParameters()
        executed.append((plan.footholds[0], (swing_now.dz_m, swing_now.dy_m)))
        stance, swing = plan.footholds[0], stance
    raise AssertionError("the robot did not reach the goal")


def test_straight_free_walk_is_the_nominal_gait(tmp_path) -> None:
    scene = make_scene(tmp_path, [], goal=(3.0, 0.0, 0.0))
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    executed = replan_episode(planner, stance, swing, scene.goal)
    previous = stance
    for f, _ in executed:
        forward, left, dyaw = step_in_stance_frame(previous, f)
        assert abs(f.yaw) < 1e-9 and abs(dyaw) < 1e-9  # zero (relative) yaw
        assert abs(abs(left) - WIDTH) < 1e-9  # nominal width
        assert f.swing is None
        previous = f
    # Equal steps of the longest normal length, then the closing steps.
    forwards = [
        step_in_stance_frame(a, b)[0]
        for (a, _), (b, _) in zip(executed, executed[1:], strict=False)
    ]
    assert all(abs(v - LIMITS.max_step_length_m) < 1e-9 for v in forwards[:-3])


def test_paper_simulation_bar_is_stepped_over_once_per_foot() -> None:
    from scenes import load_scene, resolve_scene

    scene = load_scene(resolve_scene("paper_simulation"))
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    executed = replan_episode(planner, stance, swing, scene.goal)
    feet = {stance.foot: stance, swing.foot: swing}
    over = []
    for f, (dz, dy) in executed:
        stance_now = feet[other_foot(f.foot)]
        if f.step_over:
            over.append(f.foot)
            forward = step_in_stance_frame(stance_now, f)[0]
            assert forward <= step_over.MAX_DYNAMIC_STEP_OVER_LENGTH_M + 1e-9
            # dz: what the 0.11 m bar needs, at least 5 cm above it, within the leg's reach.
            assert 0.11 + step_over.STEP_OVER_CLEARANCE_M - 1e-9 <= dz <= step_over.MAX_CLEARANCE_M
            assert abs(dy) <= step_over.MAX_SAGITTAL_OFFSET_M
        if f.x < scene.goal.x - 0.3:  # (the closing steps may turn within the goal tolerance)
            assert abs(f.yaw) < 1e-9 and abs(f.y) < 0.1  # straight on, no side step
        feet[f.foot] = f
    assert sorted(over) == ["left", "right"]


def test_committed_plan_is_kept_when_the_search_runs_out(tmp_path) -> None:
    """Replanning with too few expansions to reach the goal keeps the committed plan's rest
    (no dithering); when a moved obstacle blocks it, a search from scratch replaces it."""
    scene = make_scene(tmp_path, [box((1.5, 0.0), (0.05, 3.0, 0.08), name="bar")])
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    full = planner.plan(stance, swing, scene.goal, 40)
    assert full.reached_goal and not planner.last_stats.committed
    planner.config = replace(DETERMINISTIC, max_expansions=3)
    # the next step from the first foothold, landed 1 cm off
    landed = replace(full.footholds[0], x=full.footholds[0].x + 0.01)
    again = planner.plan(landed, stance, scene.goal, 40)
    assert again.reached_goal and planner.last_stats.committed
    assert again.footholds == full.footholds[1:]
    assert again.footholds[0].swing == full.footholds[1].swing  # the swing rides along
    check_plan(planner, landed, stance, again, scene.obstacles)
    # an obstacle on a committed foothold: the rest no longer holds
    f = full.footholds[3]
    crate = make_scene(tmp_path, [box((f.x, f.y), (0.1, 0.1, 0.5), name="crate")]).obstacles
    planner.update_obstacles([*scene.obstacles, *crate])
    blocked = planner.plan(landed, stance, scene.goal, 40)
    # ... and the planner searches from scratch with the first plan's expansions
    assert not planner.last_stats.committed and blocked.reached_goal
    assert 3 < planner.last_stats.expansions <= DETERMINISTIC.first_plan_expansions
    check_plan(planner, landed, stance, blocked, [*scene.obstacles, *crate])


def test_commitment_follows_goal_exclusions_and_short_searches(tmp_path) -> None:
    scene = make_scene(tmp_path, [box((1.5, 0.0), (0.05, 3.0, 0.08), name="bar")])
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance, swing = start_feet(scene.start)
    full = planner.plan(stance, swing, scene.goal, 40)
    committed = planner._committed
    # a plan asked with an exclusion answers for one step: the committed plan stays
    asked = planner.plan(stance, swing, scene.goal, 40, excluded=[(stance, full.footholds[0])])
    assert asked.footholds[0] != full.footholds[0] and planner._committed is committed
    # near the goal a short search finds a plan from the real feet and replaces it
    k = len(full.footholds) - 3
    here, lift = full.footholds[k - 1], full.footholds[k - 2]
    landed = replace(here, y=here.y + 0.02)
    near = planner.plan(landed, lift, scene.goal, 40)
    assert near.reached_goal and not planner.last_stats.committed
    assert 0 < planner.last_stats.expansions <= DETERMINISTIC.committed_search_expansions
    assert planner._committed is not committed and planner._committed.stance == landed
    # a new goal: the committed plan does not hold (a search, not the old closing steps)
    other = Pose2D(scene.goal.x, scene.goal.y + 0.5, 0.0)
    moved = planner.plan(landed, lift, other, 40)
    assert moved.reached_goal and not planner.last_stats.committed
    assert goal_reached(moved.footholds[-1], moved.footholds[-2], other)


def test_committed_rest_starts_at_the_closest_matching_foothold() -> None:
    """A short step leaves the plan's start and its next foothold both within the commit
    tolerance of the landed foot: the rest goes on from the closest (the foothold just
    reached), not from the start (which made the robot step in place for ever in front of
    a 0.23 m deep block)."""
    from planner.astar_commitment import CommittedPlan, committed_remainder

    goal = Pose2D(3.0, 0.0, 0.0)
    stance = Foothold("left", 1.199, 0.089, 0.0, 0.0)
    swing = Foothold("right", 1.122, -0.087, 0.0, 0.0)
    steps = (
        (Foothold("right", 1.099, -0.101, 0.0, -0.15), NOMINAL_DZ_M, 0.0),
        (Foothold("left", 1.227, 0.072, 0.0, 0.0), NOMINAL_DZ_M, 0.0),
        (Foothold("right", 1.851, -0.119, 0.0, 0.0), 0.19, 0.27),
        (Foothold("left", 2.177, 0.071, 0.0, 0.0), 0.19, 0.0),
    )
    plan = CommittedPlan(goal, stance, swing, steps, (1.0, 2.0, 3.0, 4.0))
    always = lambda *args, **kwargs: True  # noqa: E731
    # the left foot landed 5 mm past its foothold, 3.3 cm past the plan's start
    landed = Foothold("left", 1.232, 0.063, 0.0, 0.0)
    lift = Foothold("right", 1.116, -0.103, 0.0, -0.14)
    assert DETERMINISTIC.commit_tol_m > math.hypot(landed.x - stance.x, landed.y - stance.y)
    rest, cost = committed_remainder(plan, goal, landed, lift, DETERMINISTIC, always)
    assert [f for f, _, _ in rest] == [f for f, _, _ in steps[2:]]
    assert cost == pytest.approx(2.0)
    # from the plan's start the whole plan remains
    rest, cost = committed_remainder(plan, goal, stance, swing, DETERMINISTIC, always)
    assert len(rest) == 4 and cost == pytest.approx(4.0)


def test_strip_interval_matches_sampled_footprints() -> None:
    # the extent along a swing of the part of a footprint within the foot's strip, against
    # dense samples of the swept footprint (boxes, a segment and a point, random swings)
    from planner.astar_swing import strip_interval

    rng = np.random.default_rng(11)
    shapes = [
        (np.array([[1.0, -5.0], [1.1, -5.0], [1.1, 5.0], [1.0, 5.0]]), 0.0),  # a long bar
        (np.array([[0.8, -0.2], [1.1, -0.1], [1.0, 0.3], [0.7, 0.2]]), 0.0),  # a yawed box
        (np.array([[0.9, -0.3], [1.0, 0.4]]), 0.05),  # a capsule's axis
        (np.array([[1.0, 0.05]]), 0.08),  # a post
    ]
    w = 0.08
    for vertices, radius in shapes:
        # dense samples of the footprint swept by its radius
        m = len(vertices)
        if m >= 3:
            lo_xy, hi_xy = vertices.min(axis=0) - radius, vertices.max(axis=0) + radius
            pts = rng.uniform(lo_xy, hi_xy, (400_000, 2))
            inside = np.ones(len(pts), bool)
            for i in range(m):
                a, b = vertices[i], vertices[(i + 1) % m]
                cross = (b[0] - a[0]) * (pts[:, 1] - a[1]) - (b[1] - a[1]) * (pts[:, 0] - a[0])
                inside &= cross >= 0
            pts = pts[inside]
        else:
            t = rng.uniform(0, 1, (200_000, 1))
            core = vertices[0] + t * (vertices[-1] - vertices[0])
            ang = rng.uniform(0, 2 * np.pi, len(t))
            rad = radius * np.sqrt(rng.uniform(0, 1, len(t)))
            pts = core + np.c_[rad * np.cos(ang), rad * np.sin(ang)]
        for _ in range(20):
            lx, ly = rng.uniform(-0.1, 0.3), rng.uniform(-0.15, 0.15)
            ang = rng.uniform(-0.4, 0.4)
            ux, uy = np.array([np.cos(ang)]), np.array([np.sin(ang)])
            start, end = strip_interval(vertices, radius, lx, ly, ux, uy, w)
            du = (pts[:, 0] - lx) * ux[0] + (pts[:, 1] - ly) * uy[0]
            dn = -(pts[:, 0] - lx) * uy[0] + (pts[:, 1] - ly) * ux[0]
            near = np.abs(dn) <= w
            if not near.any():
                continue
            # never under the sampled extent; over it by at most the radius (the strip is
            # widened by it) plus the sampling's resolution
            assert start[0] <= du[near].min() + 1e-9 and end[0] >= du[near].max() - 1e-9
            assert du[near].min() - start[0] < radius + 0.1 * radius + 0.01
            assert end[0] - du[near].max() < radius + 0.1 * radius + 0.01


def test_a_robot_standing_too_close_to_a_wall_steps_away(tmp_path) -> None:
    # the feet stand with the upper body 0.28-0.33 m from a tall wall beside the path (less
    # than the 0.38 m every step must keep): without the escape no step is allowed and the
    # plan ends "unreachable" with the way open; with it the first step keeps at least the
    # clearance the robot has now, and the plan goes on to the goal
    from planner.astar_swing import upper_body_clear
    from planner.foothold_validity import UPPER_BODY_RADIUS_M

    wall = box((1.5, 0.43), (4.0, 0.2, 1.5), name="wall")  # face at y = 0.33
    scene = make_scene(tmp_path, [wall], goal=(2.5, 0.0, 0.0))
    planner = AStarFootsteps(scene.obstacles, LIMITS, DETERMINISTIC)
    stance = Foothold("left", 0.0, 0.095, 0.0, 0.0)
    swing = Foothold("right", 0.0, -0.095, 0.0, 0.0)
    plan = planner.plan(stance, swing, scene.goal, 10)
    assert plan.reason != "unreachable" and plan.footholds
    first = plan.footholds[0]
    region = (-1.0, -1.5, 4.0, 1.5)
    omap = planner.obstacle_map(region)
    mid0 = np.array([0.0, 0.0])
    now = omap.upper_body_distance(
        np.array([mid0[0], 0.5 * (mid0[0] + stance.x)]), np.array([mid0[1], 0.5 * stance.y])
    ).min()
    assert now < UPPER_BODY_RADIUS_M  # the robot does stand too close
    cx, cy = np.array([first.x]), np.array([first.y])
    assert not upper_body_clear(omap, stance.x, stance.y, cx, cy)[0]  # the normal rule: no
    mx, my = 0.5 * (stance.x + first.x), 0.5 * (stance.y + first.y)
    after = omap.upper_body_distance(
        np.array([mx, 0.5 * (mx + stance.x)]), np.array([my, 0.5 * (my + stance.y)])
    )
    assert after.min() >= now - 1e-9  # no closer than now


def test_crossing_axis_of_footprints() -> None:
    # the shortest way across: a bar's normal to its long side whatever its yaw, a pipe's
    # normal to its axis; a post or a square block is not elongated
    from planner.sole_geometry import obstacle_shape

    for yaw in (0.0, 0.3, -1.2):
        bar = obstacle_shape(
            Obstacle("bar", "box", (1.0, 0.0, 0.05), size=(0.1, 2.0, 0.1), yaw=yaw)
        )
        assert abs(abs(float(bar.crossing_normal @ [math.cos(yaw), math.sin(yaw)])) - 1.0) < 1e-9
        assert bar.elongation == pytest.approx(20.0)
    pipe = obstacle_shape(
        Obstacle(
            "pipe", "cylinder", (1.0, 0.0, 0.05), radius=0.05, length=0.9, axis=(0.0, 1.0, 0.0)
        )
    )
    assert abs(pipe.crossing_normal[0]) == pytest.approx(1.0, abs=1e-6)
    assert pipe.elongation == pytest.approx(9.0, rel=0.01)  # 0.9 m by 0.1 m
    post = obstacle_shape(Obstacle("post", "cylinder", (1.0, 0.0, 0.5), radius=0.1, length=1.0))
    block = obstacle_shape(Obstacle("block", "box", (1.0, 0.0, 0.05), size=(0.3, 0.3, 0.1)))
    assert post.elongation == 1.0 and block.elongation == pytest.approx(1.0)


def test_an_elongated_obstacle_is_stepped_over_only_near_square() -> None:
    # straight swings 0.8 m long over the middle of a 0.08 m bar (10 m long), at angles to its
    # normal: up to MAX_CROSSING_ANGLE_RAD they are raised, beyond it not (the design is
    # planar); a 0.12 m square block of the same height is crossed at any angle
    from planner.astar_swing import MAX_CROSSING_ANGLE_RAD, raise_swings

    limit = math.degrees(MAX_CROSSING_ANGLE_RAD)
    angles = np.radians(np.array([0.0, limit - 2.0, limit + 2.0, 40.0]))
    ex, ey = 0.8 * np.cos(angles), 0.8 * np.sin(angles)
    lx, ly = -0.4 * np.cos(angles), -0.4 * np.sin(angles)
    for obstacle, expected in (
        (Obstacle("bar", "box", (0.0, 0.0, 0.04), size=(0.1, 10.0, 0.08)), [1, 1, 0, 0]),
        (Obstacle("block", "box", (0.0, 0.0, 0.04), size=(0.12, 0.12, 0.08)), [1, 1, 1, 1]),
    ):
        obstacle_map = ObstacleMap([obstacle])
        ok = [
            raise_swings(
                obstacle_map, lx[i], ly[i], ex[i : i + 1], ey[i : i + 1], np.ones((1, 1), bool)
            )[0][0]
            for i in range(len(angles))
        ]
        assert [int(v) for v in ok] == expected, obstacle.name
