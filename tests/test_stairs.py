"""Walkable boxes and the ``stairs`` shape of the scene format: their boxes, the surface
under a point, the goal's height, the MuJoCo model, and bad input as one line."""

from __future__ import annotations

import math
import pathlib

import mujoco
import numpy as np
import pytest

from scenes import Obstacle, SceneError, load_scene
from scenes.stairs import Stairs
from scenes.surfaces import goal_height_m, surface_height_m
from sim.scene_builder import OBSTACLE_RGBA, WALKABLE_RGBA, compile_scene

BASE = """\
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [{gx}, {gy}, 0.0]
velocity = 0.3
"""
FLIGHT = """
[[obstacles]]
name = "flight"
shape = "stairs"
steps = 4
rise = 0.14
run = 0.30
width = 1.2
pos = [3.0, 0.5, 0.0]
yaw = {yaw}
"""

BAR = """
[[obstacles]]
name = "bar"
shape = "box"
size = [0.1, 1.0, 0.2]
pos = [7.0, 0.0, 0.1]
"""


def write(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    path = tmp_path / "course.toml"
    path.write_text(text, encoding="utf-8")
    return path


def flight(tmp_path, yaw=0.0, goal=(4.0, 0.0), extra=""):
    text = BASE.format(gx=goal[0], gy=goal[1]) + FLIGHT.format(yaw=yaw) + extra
    return load_scene(write(tmp_path, text))


def test_four_steps_are_three_treads_and_a_landing(tmp_path):
    scene = flight(tmp_path)
    names = [o.name for o in scene.obstacles]
    assert names == ["flight_step1", "flight_step2", "flight_step3", "flight_landing"]
    assert all(o.walkable and o.shape == "box" for o in scene.obstacles)
    tops = [o.top_z_m for o in scene.obstacles]
    assert tops == pytest.approx([0.14, 0.28, 0.42, 0.56])
    depths = [o.size[0] for o in scene.obstacles]
    assert depths == pytest.approx([0.30, 0.30, 0.30, 1.0])  # the landing's default depth
    # solid from the floor, front edges 0.30 m apart from pos along +x, 1.2 m wide
    for k, o in enumerate(scene.obstacles):
        assert o.pos[2] - 0.5 * o.size[2] == pytest.approx(0.0)
        assert o.pos[0] - 0.5 * o.size[0] == pytest.approx(3.0 + 0.3 * k)
        assert (o.pos[1], o.size[1]) == pytest.approx((0.5, 1.2))


@pytest.mark.parametrize("yaw", [0.0, 0.7, math.pi, -2.0])
def test_the_surface_under_a_point_follows_the_ascent(tmp_path, yaw):
    scene = flight(tmp_path, yaw=yaw)
    c, s = math.cos(yaw), math.sin(yaw)

    def at(along, across):  # a point in the flight's frame, from its bottom front edge
        return 3.0 + c * along - s * across, 0.5 + s * along + c * across

    for along, expected in [(-0.05, 0.0), (0.15, 0.14), (0.45, 0.28), (0.75, 0.42), (1.5, 0.56)]:
        assert surface_height_m(scene.obstacles, *at(along, 0.3)) == pytest.approx(expected)
    assert surface_height_m(scene.obstacles, *at(0.15, 0.65)) == 0.0  # beside the flight
    assert surface_height_m(scene.obstacles, *at(1.95, 0.0)) == 0.0  # behind the landing


def test_the_goal_stands_on_the_surface_under_it(tmp_path):
    assert goal_height_m(flight(tmp_path, goal=(4.4, 0.5))) == pytest.approx(0.56)
    assert goal_height_m(flight(tmp_path, goal=(6.0, 0.0))) == 0.0
    assert goal_height_m(flight(tmp_path, goal=(7.0, 0.0), extra=BAR)) == 0.0  # not walkable


def test_walkable_boxes_are_grey_in_mujoco(tmp_path):
    sm = compile_scene(flight(tmp_path, extra=BAR))
    rgba = {sm.geom_name(g): tuple(sm.model.geom_rgba[g]) for g in sm.obstacle_geom_ids}
    assert rgba["flight_landing"] == pytest.approx(WALKABLE_RGBA)
    assert rgba["bar"] == pytest.approx(OBSTACLE_RGBA)
    g = mujoco.mj_name2id(sm.model, mujoco.mjtObj.mjOBJ_GEOM, "flight_landing")
    assert sm.model.geom_size[g] == pytest.approx([0.5, 0.6, 0.28])


@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ("steps = 4", "steps = 0", "obstacles[0].steps", "from 1 to"),
        ("steps = 4", "steps = 2.5", "obstacles[0].steps", "whole number"),
        ("steps = 4\n", "", "obstacles[0].steps", "missing required key"),
        ("rise = 0.14", "rise = 0.6", "obstacles[0].rise", "<= 0.5 m"),
        ("rise = 0.14", "rise = 0.0", "obstacles[0].rise", "> 0 m"),
        ("run = 0.30", "run = -0.3", "obstacles[0].run", "> 0 m"),
        ("width = 1.2", "width = 0", "obstacles[0].width", "> 0 m"),
        ("width = 1.2", "width = 1.2\nlanding = -1", "obstacles[0].landing", "> 0 m"),
        ("pos = [3.0, 0.5, 0.0]", "pos = [3.0, 0.5, 0.2]", "obstacles[0].pos", "on the floor"),
        ("width = 1.2", "width = 1.2\nvelocity = [0.1, 0]", "obstacles[0].velocity", "allowed"),
        ("width = 1.2", "width = 1.2\nsize = [1, 1, 1]", "obstacles[0].size", "allowed keys"),
    ],
)
def test_bad_stairs_are_one_line(tmp_path, old, new, key, expected):
    text = BASE.format(gx=4.0, gy=0.0) + FLIGHT.format(yaw=0.0)
    assert old in text
    path = write(tmp_path, text.replace(old, new, 1))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "\n" not in message and key in message and expected in message, message


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('shape = "sphere"\nradius = 0.1\npos = [2, 0, 0.1]\nwalkable = true', "allowed keys"),
        ('shape = "box"\nsize = [1, 1, 0.1]\npos = [2, 0, 0.05]\nwalkable = 1', "true or false"),
        (
            'shape = "box"\nsize = [1, 1, 0.1]\npos = [2, 0, 0.05]\nwalkable = true\n'
            "velocity = [0.1, 0.0]",
            "moving box cannot be walkable",
        ),
    ],
)
def test_walkable_only_on_a_static_box(tmp_path, body, expected):
    path = write(tmp_path, BASE.format(gx=4.0, gy=0.0) + "[[obstacles]]\n" + body + "\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "\n" not in message and expected in message, message


def test_names_of_the_boxes_must_not_clash(tmp_path):
    extra = '[[obstacles]]\nname = "flight_step2"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n'
    extra += "pos = [7.0, 0.0, 0.05]\n"
    with pytest.raises(SceneError, match="duplicate obstacle name 'flight_step2'"):
        flight(tmp_path, extra=extra)


def test_the_dataclasses_validate_as_the_file_does():
    with pytest.raises(SceneError, match="rise_m must be <= 0.5"):
        Stairs("s", (0.0, 0.0, 0.0), 0.0, 3, 0.6, 0.3, 1.0)
    with pytest.raises(SceneError, match="steps must be a whole number"):
        Stairs("s", (0.0, 0.0, 0.0), 0.0, True, 0.1, 0.3, 1.0)
    with pytest.raises(SceneError, match="only a static box"):
        Obstacle("c", "cylinder", (0.0, 0.0, 0.1), radius=0.1, length=0.2, walkable=True)
    boxes = Stairs("s", (0.0, 0.0, 0.0), 0.0, 1, 0.1, 0.3, 1.0, landing_m=1.2).boxes()
    assert [b.name for b in boxes] == ["s_landing"]  # one step: a platform
    assert np.allclose(boxes[0].size, (1.2, 1.0, 0.1))


def test_the_goal_disc_is_drawn_on_the_landing(tmp_path):
    from scenes import Pose2D
    from sim.plan_decorations import PlanDecorations, draw_decorations

    sm = compile_scene(flight(tmp_path, goal=(4.4, 0.5)))
    scene = mujoco.MjvScene(sm.model, maxgeom=100)
    drawn = PlanDecorations(Pose2D(4.4, 0.5, 0.0), (), goal_height_m(sm.scene))
    assert draw_decorations(scene, drawn) >= 1
    disc = scene.geoms[0]
    assert 0.56 < disc.pos[2] < 0.58  # on the landing, not on the floor under it
    assert drawn.points_m()[-1] == pytest.approx([4.4, 0.5, 0.56])
