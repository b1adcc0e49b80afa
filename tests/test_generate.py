"""`lola generate`: reproducible, loadable courses whose content matches the difficulty."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from scenes import load_scene
from scenes.footprint import rectangle_corners, stance_rectangle
from scripts import generate

COUNT = 3


@pytest.fixture(scope="module")
def courses(tmp_path_factory):
    """{difficulty: [Scene]} for seed 5, three courses each."""
    out = tmp_path_factory.mktemp("generated")
    return {
        d: [load_scene(g.path) for g in generate.generate(5, d, COUNT, out)]
        for d in generate.DIFFICULTIES
    }


def _across(obstacle) -> np.ndarray:
    return np.array([-math.sin(obstacle.yaw), math.cos(obstacle.yaw)])


def passage_width_m(scene) -> float:
    """Gap between the facing sides of the two passage boxes, across the passage [m]."""
    left, right = scene.obstacle("passage_left"), scene.obstacle("passage_right")
    assert left.yaw == pytest.approx(right.yaw)
    centre_distance = float((np.array(left.pos[:2]) - np.array(right.pos[:2])) @ _across(left))
    return centre_distance - 0.5 * (left.size[1] + right.size[1])


def crosses_path(obstacle, scene) -> bool:
    line = np.array([[scene.start.x, scene.start.y], [scene.goal.x, scene.goal.y]])
    return obstacle.footprint_overlaps(line)


def test_same_seed_gives_byte_identical_files(tmp_path):
    # (seed 5, as the fixture: its courses pass the route check at the first attempts, so
    # generating them twice stays quick; a rejected attempt costs a whole first plan)
    a = generate.generate(5, "medium", COUNT, tmp_path / "a")
    b = generate.generate(5, "medium", COUNT, tmp_path / "b")
    assert [g.path.name for g in a] == [f"gen_medium_5_{k}.toml" for k in range(COUNT)]
    for x, y in zip(a, b, strict=True):
        assert x.path.read_bytes() == y.path.read_bytes()
    c = generate.generate(7, "medium", 1, tmp_path / "c")
    assert c[0].path.read_bytes() != a[0].path.read_bytes()


def test_every_course_loads_and_keeps_start_and_goal_free(courses):
    for difficulty, scenes in courses.items():
        assert len(scenes) == COUNT
        for scene in scenes:
            assert scene.name.startswith(f"gen_{difficulty}_5_")
            distance = math.hypot(scene.goal.x - scene.start.x, scene.goal.y - scene.start.y)
            assert 3.5 <= distance <= 6.0
            free = [
                stance_rectangle(scene.start.x, scene.start.y, scene.start.yaw),
                stance_rectangle(scene.goal.x, scene.goal.y, scene.goal.yaw),
            ] + generate.keep_out_rectangles(scene)
            for obstacle in scene.obstacles:
                assert not any(obstacle.footprint_overlaps(r) for r in free), obstacle.name


def test_courses_have_a_route_or_say_unreachable(courses):
    for scenes in courses.values():
        for scene in scenes:
            steps = generate.route_steps(scene)
            assert (steps is not None) == (scene.expect == "reached"), scene.name


def test_easy_has_only_tall_obstacles_to_walk_around(courses):
    for scene in courses["easy"]:
        assert 2 <= len(scene.obstacles) <= 3
        for obstacle in scene.obstacles:
            assert obstacle.shape in ("box", "cylinder")
            assert obstacle.z_extent()[1] >= 0.6, f"{scene.name}: {obstacle.name} is low"


def _check_bars_and_passage(scene, max_width_m: float, min_bars: int) -> None:
    bars = [o for o in scene.obstacles if o.name.startswith("bar_")]
    assert len(bars) >= min_bars, scene.name
    for bar in bars:
        depth, length, height = bar.size
        assert 0.06 <= height <= 0.10 and bar.z_extent() == pytest.approx((0.0, height))
        assert 0.05 <= depth <= 0.12
        assert length >= 1.4 and crosses_path(bar, scene), f"{scene.name}: {bar.name}"
    assert 0.5 < passage_width_m(scene) <= max_width_m
    assert any(o.name.startswith("post_") for o in scene.obstacles)


def test_medium_has_a_bar_to_step_over_and_a_narrow_passage(courses):
    for scene in courses["medium"]:
        _check_bars_and_passage(scene, 0.8, 1)


def test_hard_has_more_closer_yawed_obstacles(courses):
    for scene in courses["hard"]:
        _check_bars_and_passage(scene, 0.7, 2)
        assert len(scene.obstacles) > 5
        assert any(abs(o.yaw) > 0.0 for o in scene.obstacles if o.shape == "box")
    medium = np.mean([len(s.obstacles) / s.goal.x for s in courses["medium"]])
    hard = np.mean([len(s.obstacles) / s.goal.x for s in courses["hard"]])
    assert hard > medium  # obstacles per metre


def test_start_feet_and_float_format(tmp_path):
    # the route check starts from the feet where the episode's MuJoCo robot stands
    import mujoco

    from scenes import parse_scene
    from sim.scene_builder import compile_scene, reset

    start = [1.0, 2.0, math.pi / 2]
    scene = parse_scene(
        {"start": {"pose": start}, "goal": {"pose": [1.0, 5.0, 0.0], "velocity": 0.3}},
        source="feet",
        folder=tmp_path,
    )
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    mujoco.mj_forward(sm.model, data)
    left, right = generate.start_feet(generate_pose(*start))
    for foot, f in (("left", left), ("right", right)):
        site = data.site(f"lola/{foot}_sole")
        assert (f.x, f.y) == pytest.approx(tuple(site.xpos[:2]), abs=1e-6)
        assert f.yaw == pytest.approx(math.atan2(site.xmat[3], site.xmat[0]), abs=1e-6)
    assert [generate.format_float(v) for v in (-0.0, 1, 0.06, 1.23456789, -2.5)] == [
        "0.0",
        "1.0",
        "0.06",
        "1.23457",
        "-2.5",
    ]
    assert generate.format_value('a "b"') == '"a \\"b\\""'
    assert rectangle_corners((0, 0), 0.0, 1.0, 1.0).shape == (4, 2)


def generate_pose(x, y, yaw):
    from scenes import Pose2D

    return Pose2D(x, y, yaw)


def test_cmd_generate_writes_the_files(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    generate.add_generate_parser(parser.add_subparsers())
    args = parser.parse_args(
        ["generate", "--seed", "2", "--difficulty", "easy", "--count", "2", "--out", str(tmp_path)]
    )
    assert args.func(args) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gen_easy_2_0.toml", "gen_easy_2_1.toml"]
    assert "wrote" in capsys.readouterr().out
