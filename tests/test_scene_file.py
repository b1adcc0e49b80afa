"""Tests of the scenes package: the TOML scene format, its validation, geometry and footprints."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import pytest
import trimesh

from scenes import (
    SHAPES,
    Command,
    Obstacle,
    Pose2D,
    SceneError,
    footprint,
    list_scenes,
    load_mesh,
    load_scene,
    parse_scene,
    resolve_scene,
    scene_file,
    scenes_dir,
)

BASE = """\
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [4.0, 0.0, 0.0]
velocity = 0.3
"""


def write(tmp_path: pathlib.Path, text: str, name: str = "course.toml") -> pathlib.Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def scene_error(path: pathlib.Path, *keys: str) -> str:
    """Load ``path``, expect a SceneError, check it is one line naming file and keys."""
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for key in keys:
        assert key in message, f"{key!r} not in {message!r}"
    return message


def obstacle_error(tmp_path: pathlib.Path, body: str, *keys: str) -> str:
    return scene_error(write(tmp_path, BASE + "[[obstacles]]\n" + body), *keys)


def box_mesh(tmp_path: pathlib.Path, name: str = "rock.stl", extents=(1.0, 1.0, 1.0)):
    path = tmp_path / name
    trimesh.creation.box(extents=extents).export(path)
    return path


# --------------------------------------------------------------------------------------
# Good input.


def test_minimal_scene_gets_defaults(tmp_path):
    scene = load_scene(write(tmp_path, BASE, "my_course.toml"))
    assert scene.name == "my_course"
    assert scene.description == ""
    assert scene.seed == 0
    assert scene.path == (tmp_path / "my_course.toml").resolve()
    assert scene.start == Pose2D(0.0, 0.0, 0.0)
    assert scene.goal == Pose2D(4.0, 0.0, 0.0)
    assert scene.velocity_mps == 0.3
    assert (scene.step_time_min_s, scene.step_time_max_s) == (0.7, 1.2)
    assert scene.obstacles == scene.footsteps == scene.pushes == ()
    assert scene.model_error.upper_body_mass_scale == 1.0


def test_full_scene(tmp_path):
    box_mesh(tmp_path)
    text = """\
name = "paper_simulation"
description = "a bar and a rock"
seed = 7
[start]
pose = [0, 0, 0.1]
[goal]
pose = [4.0, 0.5, 0.0]
velocity = 0.5
[walking]
step_time = [0.8, 1.0]
[[obstacles]]
name = "bar"
shape = "box"
size = [0.1, 1.0, 0.12]
pos = [1.6, 0.0, 0.06]
yaw = 0.2
[[obstacles]]
shape = "cylinder"
radius = 0.05
length = 1.0
axis = [0, 2, 0]
pos = [2.5, 0.0, 0.05]
[[obstacles]]
shape = "sphere"
radius = 0.1
pos = [3.0, 1.0, 0.1]
[[obstacles]]
name = "rock"
shape = "mesh"
file = "rock.stl"
scale = [0.2, 0.4, 0.1]
pos = [3.5, -1.0, 0.05]
[[obstacles]]
shape = "capsule"
radius = 0.03
length = 0.5
pos = [1.0, 2.0, 0.28]
[[footsteps]]
foot = "left"
pose = [0.3, 0.1, 0.0]
clearance = 0.05
[[footsteps]]
foot = "right"
pose = [0.6, -0.1, 0.0]
[[pushes]]
time = 2.0
force = [50.0, 0.0, -10]
duration = 0.1
[model_error]
upper_body_mass_scale = 1.2
"""
    scene = load_scene(write(tmp_path, text))
    assert scene.name == "paper_simulation"
    assert scene.description == "a bar and a rock"
    assert scene.seed == 7
    assert scene.start.yaw == 0.1
    assert (scene.step_time_min_s, scene.step_time_max_s) == (0.8, 1.0)
    names = [o.name for o in scene.obstacles]
    assert names == ["bar", "obstacle_1", "obstacle_2", "rock", "obstacle_4"]
    assert [o.shape for o in scene.obstacles] == ["box", "cylinder", "sphere", "mesh", "capsule"]
    bar = scene.obstacle("bar")
    assert bar.size == (0.1, 1.0, 0.12) and bar.yaw == 0.2
    assert scene.obstacles[1].axis == (0.0, 1.0, 0.0)  # normalised
    assert scene.obstacles[4].axis == (0.0, 0.0, 1.0)  # default vertical
    rock = scene.obstacle("rock")
    assert rock.mesh_file == (tmp_path / "rock.stl").resolve()
    assert rock.scale == (0.2, 0.4, 0.1)
    assert scene.footsteps[0].foot == "left" and scene.footsteps[0].clearance_m == 0.05
    assert scene.footsteps[1].clearance_m is None
    assert scene.pushes[0].force_n == (50.0, 0.0, -10.0)
    assert scene.pushes[0].time_s == 2.0 and scene.pushes[0].duration_s == 0.1
    assert scene.model_error.upper_body_mass_scale == 1.2
    with pytest.raises(SceneError, match="Available obstacle names"):
        scene.obstacle("nope")


def test_mesh_vertices_are_scaled_yawed_and_translated(tmp_path):
    box_mesh(tmp_path, extents=(2.0, 2.0, 2.0))  # vertices at +-1
    text = (
        BASE
        + """
[[obstacles]]
shape = "mesh"
file = "rock.stl"
scale = 0.5
pos = [2.0, 1.0, 0.5]
yaw = 0.7853981633974483
"""
    )
    rock = load_scene(write(tmp_path, text)).obstacles[0]
    assert rock.scale == (0.5, 0.5, 0.5)
    vertices = rock.vertices_world()
    faces = rock.faces()
    assert vertices.shape == (8, 3) and faces.shape == (12, 3)
    assert faces.max() < len(vertices)
    np.testing.assert_allclose(vertices.mean(axis=0), [2.0, 1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(vertices[:, 2].min(), 0.0, atol=1e-12)
    # A unit square yawed by 45 degrees reaches sqrt(2) / 2 from its centre along x.
    np.testing.assert_allclose(vertices[:, 0].max() - 2.0, math.sqrt(0.5), atol=1e-12)
    assert rock.z_extent() == pytest.approx((0.0, 1.0))


def test_mesh_in_subfolder_and_relative_dotdot_inside_folder(tmp_path):
    (tmp_path / "meshes").mkdir()
    box_mesh(tmp_path / "meshes", "stone.obj", extents=(0.2, 0.2, 0.2))
    text = (
        BASE
        + """
[[obstacles]]
shape = "mesh"
file = "meshes/../meshes/stone.obj"
pos = [2.0, 0.0, 0.1]
"""
    )
    rock = load_scene(write(tmp_path, text)).obstacles[0]
    assert rock.mesh_file == (tmp_path / "meshes" / "stone.obj").resolve()


def test_parse_scene_validates_a_dict(tmp_path):
    data = {
        "start": {"pose": [0, 0, 0]},
        "goal": {"pose": [1, 0, 0], "velocity": 1},
        "obstacles": [{"shape": "sphere", "radius": 0.1, "pos": [0.8, 0.0, 0.1]}],
    }
    scene = parse_scene(data, source="generated/sphere_course.toml", folder=tmp_path)
    assert scene.name == "sphere_course"
    assert scene.path is None
    assert scene.velocity_mps == 1.0 and isinstance(scene.velocity_mps, float)
    assert scene.obstacles[0].name == "obstacle_0"
    data["goal"]["velocity"] = -1
    with pytest.raises(SceneError, match=r"generated/sphere_course.toml: goal.velocity"):
        parse_scene(data, source="generated/sphere_course.toml", folder=tmp_path)


def test_scene_is_frozen_and_replace_revalidates(tmp_path):
    scene = load_scene(write(tmp_path, BASE))
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.seed = 3  # type: ignore[misc]
    assert dataclasses.replace(scene, seed=3).seed == 3
    with pytest.raises(SceneError, match="velocity_mps"):
        dataclasses.replace(scene, velocity_mps=-1.0)
    with pytest.raises(SceneError, match="step_time_min_s"):
        dataclasses.replace(scene, step_time_min_s=2.0)


def test_dataclasses_validate_on_construction():
    with pytest.raises(SceneError, match="radius"):
        Obstacle(name="ball", shape="sphere", pos=(0, 0, 0))
    with pytest.raises(SceneError, match="does not take size"):
        Obstacle(name="ball", shape="sphere", pos=(0, 0, 0), radius=0.1, size=(1, 1, 1))
    with pytest.raises(SceneError, match="axis must be non-zero"):
        Obstacle(name="bar", shape="capsule", pos=(0, 0, 0), radius=0.1, length=1, axis=(0, 0, 0))
    with pytest.raises(SceneError, match="unknown shape"):
        Obstacle(name="x", shape="cone", pos=(0, 0, 0))
    with pytest.raises(SceneError, match="finite"):
        Pose2D(math.nan, 0.0, 0.0)
    bar = Obstacle(
        name="bar", shape="cylinder", pos=(0, 0, 0), radius=0.1, length=1, axis=(3, 0, 4)
    )
    assert bar.axis == pytest.approx((0.6, 0.0, 0.8))


@pytest.mark.parametrize(
    "old, new, key",
    [
        ("pose = [0.0, 0.0, 0.0]", "pose = [1e300, 0.0, 0.0]", "start.pose[0]"),
        ("pose = [4.0, 0.0, 0.0]", "pose = [4.0, -1000.5, 0.0]", "goal.pose[1]"),
        ("velocity = 0.3", 'velocity = 0.3\n[[obstacles]]\nshape = "sphere"\nradius = 0.1\n'
         "pos = [2, 0, 2e3]", "obstacles[0].pos[2]"),
        ("velocity = 0.3", 'velocity = 0.3\n[[footsteps]]\nfoot = "left"\n'
         "pose = [1001, 0, 0]", "footsteps[0].pose[0]"),
        ("velocity = 0.3", "velocity = 0.3\n[[commands]]\ntime = 1\ngoal = [0, 1e9, 0]",
         "commands[0].goal[1]"),
    ],
    ids=["start", "goal", "obstacle", "footstep", "command"],
)  # fmt: skip
def test_positions_beyond_1000_m_are_bad_input(tmp_path, old, new, key):
    """Far positions crashed lola run (the floor grid, the step geometry overflowed; a start
    at 1e300 m fell at once); found while fuzzing `lola validate` (tests/test_validate_fuzz.py)."""
    scene_error(write(tmp_path, BASE.replace(old, new, 1)), key, "<= 1000 m")


def test_a_scene_built_in_code_checks_its_positions(tmp_path):
    scene = load_scene(write(tmp_path, BASE))
    far = Pose2D(0.0, 1000.5, 0.0)  # a pose itself may be anywhere (the planner's are)
    with pytest.raises(SceneError, match=r"Scene.goal.y must be >= -1000 m"):
        dataclasses.replace(scene, goal=far)
    with pytest.raises(SceneError, match=r"Scene.commands\[0\].goal.y must be >= -1000 m"):
        dataclasses.replace(scene, commands=(Command(1.0, goal=far),))


def test_scene_error_is_a_value_error_with_parts(tmp_path):
    path = write(tmp_path, BASE.replace("velocity = 0.3", "velocity = 0"))
    with pytest.raises(ValueError) as info:
        load_scene(path)
    err = info.value
    assert isinstance(err, SceneError)
    assert (err.source, err.key) == (str(path), "goal.velocity")
    assert str(err) == f"{path}: goal.velocity: {err.problem}"


# --------------------------------------------------------------------------------------
# Finding scenes.


def test_resolve_scene_by_path_and_by_name(tmp_path, monkeypatch):
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    write(shipped, BASE, "stairs.toml")
    write(shipped, BASE, "bar.toml")
    monkeypatch.setattr(scene_file, "scenes_dir", lambda: shipped)
    assert list_scenes() == [shipped / "bar.toml", shipped / "stairs.toml"]
    elsewhere = write(tmp_path, BASE, "mine.toml")
    assert resolve_scene(str(elsewhere)) == elsewhere
    assert resolve_scene("stairs") == shipped / "stairs.toml"
    with pytest.raises(SceneError) as info:
        resolve_scene("stair")
    assert "'stair'" in str(info.value)
    assert "['bar', 'stairs']" in str(info.value)


def test_scenes_dir_is_the_package_folder():
    assert scenes_dir() == pathlib.Path(scene_file.__file__).resolve().parent
    assert all(p.suffix == ".toml" and p.parent == scenes_dir() for p in list_scenes())


@pytest.mark.parametrize("path", list_scenes(), ids=lambda p: p.stem)
def test_every_shipped_scene_loads(path):
    scene = load_scene(path)
    assert scene.path == path.resolve()


# --------------------------------------------------------------------------------------
# Bad files.


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    scene_error(path, "does not exist")


def test_directory_instead_of_file(tmp_path):
    scene_error(tmp_path, "not a file")


@pytest.mark.parametrize("content", [b"", b"  \n\t\n"], ids=["empty", "whitespace"])
def test_empty_file(tmp_path, content):
    path = tmp_path / "empty.toml"
    path.write_bytes(content)
    scene_error(path, "empty")


def test_binary_file(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(bytes(range(256)))
    scene_error(path, "not a text file")


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(BASE.encode() + 'description = "Gr\xfc\xdfe"\n'.encode("latin-1"))
    scene_error(path, "not UTF-8")


@pytest.mark.parametrize(
    "text", ["[start\npose = [0, 0, 0]\n", "velocity 0.3\n", BASE + "[start]\n"]
)
def test_toml_syntax_error(tmp_path, text):
    scene_error(write(tmp_path, text), "TOML syntax error", "line")


def test_top_level_not_table_inside_parse_scene(tmp_path):
    with pytest.raises(SceneError, match="must be a table"):
        parse_scene([1, 2], source="x.toml", folder=tmp_path)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------
# Commands and moving obstacles.

BOX = 'shape = "box"\nsize = [0.3, 0.3, 0.4]\npos = [1.5, -0.6, 0.2]\n'


def test_commands_and_obstacle_velocity(tmp_path):
    text = (
        BASE
        + "[[obstacles]]\n"
        + BOX
        + "velocity = [0.0, 0.14]\n"
        + "[[obstacles]]\n"
        + 'shape = "sphere"\nradius = 0.1\npos = [3, 1, 0.1]\n'
        + "[[commands]]\ntime = 5\ngoal = [2.0, 1.0, 1.5]\n"
        + "[[commands]]\ntime = 0.5\nvelocity = 0.2\n"
        + "[[commands]]\ntime = 7.0\ngoal = [1, 1, 0]\nvelocity = 2\n"
    )
    scene = load_scene(write(tmp_path, text))
    box, ball = scene.obstacles
    assert box.velocity == (0.0, 0.14) and box.moving
    assert ball.velocity == (0.0, 0.0) and not ball.moving
    assert box.pos_at(2.0) == pytest.approx((1.5, -0.32, 0.2))
    moved = box.at_time(2.0)
    assert moved.pos == pytest.approx((1.5, -0.32, 0.2)) and moved.velocity == box.velocity
    assert moved.size == box.size and moved.name == box.name
    assert ball.at_time(3.0) is ball
    # file order is kept; the episode sorts by time
    assert [c.time_s for c in scene.commands] == [5.0, 0.5, 7.0]
    first, second, third = scene.commands
    assert first.goal == Pose2D(2.0, 1.0, 1.5) and first.velocity_mps is None
    assert second.goal is None and second.velocity_mps == 0.2
    assert third.goal == Pose2D(1.0, 1.0, 0.0) and third.velocity_mps == 2.0
    assert load_scene(write(tmp_path, BASE, "plain.toml")).commands == ()


def test_command_and_velocity_dataclasses_validate():
    with pytest.raises(SceneError, match="needs a goal, a velocity_mps or both"):
        Command(time_s=1.0)
    with pytest.raises(SceneError, match="time_s"):
        Command(time_s=-1.0, velocity_mps=0.3)
    with pytest.raises(SceneError, match="velocity_mps"):
        Command(time_s=1.0, velocity_mps=0.0)
    with pytest.raises(SceneError, match="speed"):
        Obstacle("a", "sphere", (0, 0, 0), radius=0.1, velocity=(2.0, 0.1))
    with pytest.raises(SceneError, match="velocity"):
        Obstacle("a", "sphere", (0, 0, 0), radius=0.1, velocity=(0.1,))


@pytest.mark.parametrize(
    ("body", "key", "expected"),
    [
        ("time = 1\nvelocity = 0.3\nspeed = 1\n", "commands[0].speed", "time, goal, velocity"),
        ('time = "soon"\nvelocity = 0.3\n', "commands[0].time", "must be a number, got string"),
        ("time = true\nvelocity = 0.3\n", "commands[0].time", "must be a number, got boolean"),
        ("time = -1\nvelocity = 0.3\n", "commands[0].time", ">= 0 s"),
        ("time = nan\nvelocity = 0.3\n", "commands[0].time", "must be finite"),
        ("time = inf\ngoal = [1, 0, 0]\n", "commands[0].time", "must be finite"),
        ("velocity = 0.3\n", "commands[0].time", "missing required key"),
        ("time = 1\n", "commands[0]", "goal = [x, y, yaw]"),
        ("time = 1\nvelocity = 0\n", "commands[0].velocity", "> 0 m/s"),
        ("time = 1\nvelocity = 2.5\n", "commands[0].velocity", "<= 2 m/s"),
        ("time = 1\nvelocity = nan\n", "commands[0].velocity", "must be finite"),
        ('time = 1\nvelocity = "fast"\n', "commands[0].velocity", "must be a number"),
        ("time = 1\ngoal = [1, 0]\n", "commands[0].goal", "[x, y, yaw]"),
        ("time = 1\ngoal = [1, nan, 0]\n", "commands[0].goal[1]", "must be finite"),
        ('time = 1\ngoal = "there"\n', "commands[0].goal", "[x, y, yaw]"),
    ],
    ids=[
        "unknown-key",
        "time-string",
        "time-boolean",
        "negative-time",
        "nan-time",
        "inf-time",
        "missing-time",
        "neither-goal-nor-velocity",
        "velocity-zero",
        "velocity-too-fast",
        "velocity-nan",
        "velocity-string",
        "goal-two-numbers",
        "goal-nan",
        "goal-string",
    ],
)
def test_bad_command(tmp_path, body, key, expected):
    scene_error(write(tmp_path, BASE + "[[commands]]\n" + body), key, expected)


def test_command_without_goal_or_velocity_names_both(tmp_path):
    message = scene_error(
        write(tmp_path, BASE + "[[commands]]\ntime = 1\n"), "commands[0]", "goal", "velocity"
    )
    assert "> 0 m/s and <= 2 m/s" in message


def test_commands_must_be_an_array_of_tables(tmp_path):
    scene_error(write(tmp_path, "commands = 3\n" + BASE), "commands", "array of tables")
    scene_error(write(tmp_path, "commands = [1]\n" + BASE), "commands[0]", "must be a table")


@pytest.mark.parametrize(
    ("velocity", "key", "expected"),
    [
        ("[0.0, 2.5]", "obstacles[0].velocity", "<= 2 m/s"),
        ("[1.5, 1.5]", "obstacles[0].velocity", "2.12132 m/s is too fast"),
        ("[0.1]", "obstacles[0].velocity", "[vx, vy] in [m/s] (2 numbers)"),
        ("[0.1, 0.0, 0.0]", "obstacles[0].velocity", "[vx, vy]"),
        ("0.1", "obstacles[0].velocity", "[vx, vy]"),
        ("[nan, 0.0]", "obstacles[0].velocity[0]", "must be finite"),
        ("[0.0, -inf]", "obstacles[0].velocity[1]", "must be finite"),
        ('[0.0, "x"]', "obstacles[0].velocity[1]", "must be a number"),
    ],
    ids=["too-fast", "too-fast-diagonal", "one", "three", "scalar", "nan", "inf", "string"],
)
def test_bad_obstacle_velocity(tmp_path, velocity, key, expected):
    obstacle_error(tmp_path, BOX + f"velocity = {velocity}\n", key, expected)


def test_velocity_is_a_key_of_every_shape(tmp_path):
    message = obstacle_error(
        tmp_path, BOX + "velocity = [0, 0]\nspeed = 1\n", "obstacles[0].speed", "velocity"
    )
    assert "allowed keys for a box" in message


def test_start_overlap_is_checked_at_time_zero(tmp_path):
    # moving into the start footprint later is allowed (the check is at t = 0) ...
    later = 'shape = "box"\nsize = [0.2, 0.2, 0.4]\npos = [0.0, -1.0, 0.2]\n'
    scene = load_scene(write(tmp_path, BASE + "[[obstacles]]\n" + later + "velocity = [0, 0.5]\n"))
    assert scene.obstacles[0].at_time(2.0).pos == pytest.approx((0.0, 0.0, 0.2))
    # ... standing on it at t = 0 is not, even when moving away
    now = 'shape = "box"\nsize = [0.2, 0.2, 0.4]\npos = [0.0, 0.0, 0.2]\nvelocity = [0, 1]\n'
    obstacle_error(tmp_path, now, "obstacles[0]", "overlaps the robot's standing footprint")


# --------------------------------------------------------------------------------------
# Unknown keys, at every level.


@pytest.mark.parametrize(
    ("text", "key", "allowed"),
    [
        ("colour = 1\n" + BASE, "colour", "name, description, seed, start, goal"),
        (BASE.replace("[goal]", "speed = 1\n[goal]"), "start.speed", "pose"),
        (BASE + "speed = 1\n", "goal.speed", "pose, velocity"),
        (BASE + "[walking]\nstep_times = [1, 2]\n", "walking.step_times", "step_time"),
        (
            BASE + '[[obstacles]]\nshape = "box"\nsize = [1, 1, 1]\npos = [2, 0, 0]\ncolor = 1\n',
            "obstacles[0].color",
            "name, shape, pos, yaw, size",
        ),
        (
            BASE + '[[footsteps]]\nfoot = "left"\npose = [0, 0, 0]\nheight = 1\n',
            "footsteps[0].height",
            "foot, pose, clearance",
        ),
        (
            BASE + "[[pushes]]\ntime = 1\nforce = [1, 0, 0]\nduration = 1\nwhere = 1\n",
            "pushes[0].where",
            "time, force, duration",
        ),
        (BASE + "[model_error]\nmass = 1\n", "model_error.mass", "upper_body_mass_scale"),
    ],
    ids=["top", "start", "goal", "walking", "obstacle", "footstep", "push", "model_error"],
)
def test_unknown_key(tmp_path, text, key, allowed):
    message = scene_error(write(tmp_path, text), key, "unknown key", allowed)
    assert message.index(key) < message.index("unknown key")


@pytest.mark.parametrize("key", ["\\r", "\\n", "\\u00a0", "\\u2028"])
def test_an_unknown_key_with_a_line_break_stays_one_line(tmp_path, key):
    """lola run printed such a key as is, over two lines; found by tests/test_validate_fuzz.py."""
    text = BASE.replace("velocity = 0.3", f'velocity = 0.3\n"{key}" = 1')
    raw_key = key.encode().decode("unicode_escape")
    message = scene_error(write(tmp_path, text), f"goal.{raw_key!r}: unknown key")
    assert len(message.splitlines()) == 1


def test_key_of_another_shape_names_the_shapes_keys(tmp_path):
    message = obstacle_error(
        tmp_path,
        'shape = "sphere"\nradius = 0.1\nsize = [1, 1, 1]\npos = [2, 0, 0.1]\n',
        "obstacles[0].size",
        "for a sphere",
        "name, shape, pos, yaw, radius",
    )
    assert "length" not in message


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('shape = "box"\nsize = [1, 1, 1]\npos = [2, 0, 0]\naxis = [1, 0, 0]\n', "axis"),
        ('shape = "cylinder"\nradius = 1\nlength = 1\npos = [5, 0, 0]\nscale = 2\n', "scale"),
        ('shape = "capsule"\nradius = 1\nlength = 1\npos = [5, 0, 0]\nfile = "a.stl"\n', "file"),
    ],
)
def test_shape_rejects_other_shapes_keys(tmp_path, body, key):
    obstacle_error(tmp_path, body, f"obstacles[0].{key}", "allowed keys")


# --------------------------------------------------------------------------------------
# Wrong types and values.


@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ("velocity = 0.3", 'velocity = "fast"', "goal.velocity", "must be a number, got string"),
        ("velocity = 0.3", "velocity = true", "goal.velocity", "must be a number, got boolean"),
        ("pose = [4.0, 0.0, 0.0]", "pose = [4.0, false, 0.0]", "goal.pose[1]", "boolean"),
        ("velocity = 0.3", "velocity = 1979-05-27", "goal.velocity", "must be a number"),
        ("[start]\npose = [0.0, 0.0, 0.0]\n", "start = 3\n", "start", "must be a table"),
    ],
    ids=["string", "boolean", "boolean-in-pose", "date", "table"],
)
def test_wrong_type(tmp_path, old, new, key, expected):
    scene_error(write(tmp_path, BASE.replace(old, new)), key, expected)


@pytest.mark.parametrize(
    ("prefix", "key", "expected"),
    [
        ("seed = 1.5\n", "seed", "must be an integer"),
        ("seed = true\n", "seed", "must be an integer"),
        ("seed = -1\n", "seed", ">= 0"),
        ("name = 3\n", "name", "must be a string"),
        ('name = ""\n', "name", "must not be empty"),
        ('description = """two\nlines"""\n', "description", "one line"),
        ("obstacles = 3\n", "obstacles", "array of tables"),
        ("footsteps = [1]\n", "footsteps[0]", "must be a table"),
    ],
)
def test_wrong_top_level_value(tmp_path, prefix, key, expected):
    scene_error(write(tmp_path, prefix + BASE), key, expected)


@pytest.mark.parametrize(
    "pose", ["[0.0, 0.0]", "[0.0, 0.0, 0.0, 0.0]", "[]", '"0 0 0"', "0.0", "[[0.0], 0.0, 0.0]"]
)
def test_pose_needs_three_numbers(tmp_path, pose):
    text = BASE.replace("pose = [0.0, 0.0, 0.0]", f"pose = {pose}")
    scene_error(
        write(tmp_path, text),
        "start.pose",
        "[x, y, yaw]" if pose != "[[0.0], 0.0, 0.0]" else "must be a number",
    )


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("velocity = 0.3", "velocity = nan", "goal.velocity"),
        ("velocity = 0.3", "velocity = inf", "goal.velocity"),
        ("pose = [4.0, 0.0, 0.0]", "pose = [4.0, 0.0, -inf]", "goal.pose[2]"),
        ("pose = [0.0, 0.0, 0.0]", "pose = [nan, 0.0, 0.0]", "start.pose[0]"),
    ],
)
def test_nan_and_inf(tmp_path, old, new, key):
    scene_error(write(tmp_path, BASE.replace(old, new)), key, "must be finite")


def test_nan_in_obstacle_position(tmp_path):
    obstacle_error(
        tmp_path,
        'shape = "sphere"\nradius = 0.1\npos = [2, +inf, 0]\n',
        "obstacles[0].pos[1]",
        "finite",
    )


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('shape = "box"\nsize = [0.0, 1, 1]\npos = [2, 0, 0]\n', "obstacles[0].size[0]"),
        ('shape = "box"\nsize = [1, -1, 1]\npos = [2, 0, 0]\n', "obstacles[0].size[1]"),
        ('shape = "box"\nsize = [1, 1, 100.5]\npos = [2, 0, 0]\n', "obstacles[0].size[2]"),
        ('shape = "sphere"\nradius = 0\npos = [2, 0, 0]\n', "obstacles[0].radius"),
        ('shape = "sphere"\nradius = 1e3\npos = [1000, 0, 0]\n', "obstacles[0].radius"),
        ('shape = "cylinder"\nradius = -0.1\nlength = 1\npos = [2, 0, 0]\n', "obstacles[0].radius"),
        ('shape = "cylinder"\nradius = 0.1\nlength = 0\npos = [2, 0, 0]\n', "obstacles[0].length"),
        (
            'shape = "capsule"\nradius = 0.1\nlength = 101\npos = [200, 0, 0]\n',
            "obstacles[0].length",
        ),
    ],
)
def test_sizes_must_be_positive_and_sane(tmp_path, body, key):
    obstacle_error(tmp_path, body, key, "> 0 m and <= 100 m")


def test_box_size_needs_three_numbers(tmp_path):
    obstacle_error(
        tmp_path,
        'shape = "box"\nsize = [1, 1]\npos = [2, 0, 0]\n',
        "obstacles[0].size",
        "3 numbers",
    )


@pytest.mark.parametrize("shape", ['"cone"', '"Box"', '""'])
def test_unknown_shape_lists_the_five(tmp_path, shape):
    message = obstacle_error(
        tmp_path, f"shape = {shape}\npos = [2, 0, 0]\n", "obstacles[0].shape", "unknown shape"
    )
    assert "box, cylinder, sphere, capsule, mesh" in message
    assert SHAPES == ("box", "cylinder", "sphere", "capsule", "mesh")


def test_missing_shape_lists_the_five(tmp_path):
    obstacle_error(
        tmp_path,
        "pos = [2, 0, 0]\nradius = 1\n",
        "obstacles[0].shape",
        "missing",
        "box, cylinder, sphere, capsule, mesh",
    )


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('shape = "box"\npos = [2, 0, 0]\n', "obstacles[0].size"),
        ('shape = "box"\nsize = [1, 1, 1]\n', "obstacles[0].pos"),
        ('shape = "cylinder"\nradius = 0.1\npos = [2, 0, 0]\n', "obstacles[0].length"),
        ('shape = "mesh"\npos = [2, 0, 0]\n', "obstacles[0].file"),
    ],
)
def test_missing_obstacle_key(tmp_path, body, key):
    obstacle_error(tmp_path, body, key, "missing required key")


def test_zero_axis(tmp_path):
    obstacle_error(
        tmp_path,
        'shape = "capsule"\nradius = 0.1\nlength = 1\npos = [2, 0, 0.5]\naxis = [0, 0.0, 0]\n',
        "obstacles[0].axis",
        "non-zero",
    )


def test_step_time_min_above_max(tmp_path):
    text = BASE + "[walking]\nstep_time = [1.2, 0.7]\n"
    scene_error(write(tmp_path, text), "walking.step_time", "T_step,min 1.2 s is above")


@pytest.mark.parametrize(
    ("value", "expected"),
    [("[0.0, 1.0]", "> 0 s"), ("[1.0, 5.5]", "<= 5 s"), ("[1.0]", "2 numbers"), ("1.0", "2")],
)
def test_step_time_range_and_form(tmp_path, value, expected):
    text = BASE + f"[walking]\nstep_time = {value}\n"
    scene_error(write(tmp_path, text), "walking.step_time", expected)


@pytest.mark.parametrize(
    ("text", "key", "expected"),
    [
        ("[goal]\npose = [4, 0, 0]\nvelocity = 0.3\n", "start", "missing required table [start]"),
        ("[start]\npose = [0, 0, 0]\n", "goal", "missing required table [goal]"),
        ("[start]\n[goal]\npose = [4, 0, 0]\nvelocity = 0.3\n", "start.pose", "missing"),
        ("[start]\npose = [0, 0, 0]\n[goal]\nvelocity = 0.3\n", "goal.pose", "missing"),
        ("[start]\npose = [0, 0, 0]\n[goal]\npose = [4, 0, 0]\n", "goal.velocity", "missing"),
        ("# only a comment\n", "start", "missing required table"),
    ],
)
def test_missing_required(tmp_path, text, key, expected):
    scene_error(write(tmp_path, text), key, expected)


@pytest.mark.parametrize(
    ("velocity", "expected"), [("0", "> 0 m/s"), ("-0.1", "> 0 m/s"), ("2.5", "<= 2 m/s")]
)
def test_velocity_range(tmp_path, velocity, expected):
    text = BASE.replace("velocity = 0.3", f"velocity = {velocity}")
    scene_error(write(tmp_path, text), "goal.velocity", expected)


# --------------------------------------------------------------------------------------
# Names.


def test_duplicate_obstacle_names(tmp_path):
    text = (
        BASE
        + """
[[obstacles]]
name = "bar"
shape = "sphere"
radius = 0.1
pos = [2, 0, 0.1]
[[obstacles]]
name = "bar"
shape = "sphere"
radius = 0.1
pos = [3, 0, 0.1]
"""
    )
    scene_error(write(tmp_path, text), "obstacles[1].name", "duplicate", "'bar'", "obstacles[0]")


def test_explicit_name_clashing_with_a_default_name(tmp_path):
    text = (
        BASE
        + """
[[obstacles]]
shape = "sphere"
radius = 0.1
pos = [2, 0, 0.1]
[[obstacles]]
name = "obstacle_0"
shape = "sphere"
radius = 0.1
pos = [3, 0, 0.1]
"""
    )
    scene_error(write(tmp_path, text), "obstacles[1].name", "duplicate", "'obstacle_0'")


def test_floor_is_reserved(tmp_path):
    obstacle_error(
        tmp_path,
        'name = "floor"\nshape = "box"\nsize = [1, 1, 1]\npos = [2, 0, -0.5]\n',
        "obstacles[0].name",
        "reserved",
        "'floor'",
    )


@pytest.mark.parametrize("name", ["a/b", "/tmp/elsewhere", "..", "."])
def test_a_scene_name_must_name_a_folder_inside_outputs(tmp_path, name):
    """The name is the default output folder (outputs/<name>/): "..", "/abs" or "a/b" would
    write elsewhere."""
    scene_error(write(tmp_path, f'name = "{name}"\n' + BASE), "name", f"{name!r}", "outputs/")
    with pytest.raises(SceneError, match="folder inside outputs/"):
        dataclasses.replace(load_scene(write(tmp_path, BASE)), name=name)


@pytest.mark.parametrize("name", ["world", "a/b", "lola/torso"])
def test_names_mujoco_refuses_are_bad_input(tmp_path, name):
    """dm_control raised a bare ValueError (a traceback) for these while composing the
    scene; found while fuzzing `lola validate` (tests/test_validate_fuzz.py)."""
    obstacle_error(
        tmp_path,
        f'name = "{name}"\nshape = "box"\nsize = [1, 1, 1]\npos = [2, 0, -0.5]\n',
        "obstacles[0].name",
        f"{name!r}",
    )


def test_empty_obstacle_name(tmp_path):
    obstacle_error(
        tmp_path,
        'name = " "\nshape = "sphere"\nradius = 1\npos = [5, 0, 0]\n',
        "obstacles[0].name",
        "must not be empty",
    )


# --------------------------------------------------------------------------------------
# Meshes.


def test_missing_mesh_file(tmp_path):
    box_mesh(tmp_path, "other.stl")
    obstacle_error(
        tmp_path,
        'shape = "mesh"\nfile = "rock.stl"\npos = [2, 0, 0]\n',
        "obstacles[0].file",
        "does not exist",
        "other.stl",
    )


def test_mesh_outside_the_scene_folder(tmp_path):
    scene_folder = tmp_path / "scene"
    scene_folder.mkdir()
    box_mesh(tmp_path)
    path = write(
        scene_folder,
        BASE + '[[obstacles]]\nshape = "mesh"\nfile = "../rock.stl"\npos = [2, 0, 0]\n',
    )
    scene_error(path, "obstacles[0].file", "outside the scene's folder")


def test_absolute_mesh_path_outside_the_folder(tmp_path):
    scene_folder = tmp_path / "scene"
    scene_folder.mkdir()
    rock = box_mesh(tmp_path)
    path = write(
        scene_folder, BASE + f'[[obstacles]]\nshape = "mesh"\nfile = "{rock}"\npos = [2, 0, 0]\n'
    )
    scene_error(path, "obstacles[0].file", "outside the scene's folder")


def test_mesh_symlink_pointing_outside_the_folder(tmp_path):
    scene_folder = tmp_path / "scene"
    scene_folder.mkdir()
    rock = box_mesh(tmp_path)
    (scene_folder / "rock.stl").symlink_to(rock)
    path = write(
        scene_folder, BASE + '[[obstacles]]\nshape = "mesh"\nfile = "rock.stl"\npos = [2, 0, 0]\n'
    )
    scene_error(path, "obstacles[0].file", "outside the scene's folder")


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("rock.stl", b"hello world\n"),
        ("rock.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"),  # vertices but no faces
        ("rock.xyz", b"0 0 0\n"),  # a format trimesh does not know
    ],
    ids=["garbage", "no-faces", "unknown-format"],
)
def test_mesh_trimesh_cannot_load(tmp_path, name, content):
    (tmp_path / name).write_bytes(content)
    obstacle_error(
        tmp_path,
        f'shape = "mesh"\nfile = "{name}"\npos = [2, 0, 0]\n',
        "obstacles[0].file",
        "trimesh cannot load",
        name,
    )


def test_mesh_without_faces_is_a_scene_error_naming_the_file(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(SceneError) as info:
        load_mesh(path)
    assert str(info.value) == f"{path}: the mesh has no faces (0 vertices)"
    obstacle_error(
        tmp_path,
        'shape = "mesh"\nfile = "flat.obj"\npos = [2, 0, 0]\n',
        "obstacles[0].file",
        "trimesh cannot load flat.obj as a mesh with faces: the mesh has no faces (0 vertices)",
    )


@pytest.mark.parametrize(
    ("scale", "expected"),
    [
        ("0", "> 0"),
        ("[1, -1, 1]", "> 0"),
        ("[1, 1]", "a number or [sx, sy, sz]"),
        ('"big"', "a number or [sx, sy, sz]"),
        ("500", "over the 100 m limit"),
    ],
)
def test_bad_mesh_scale(tmp_path, scale, expected):
    box_mesh(tmp_path)
    obstacle_error(
        tmp_path,
        f'shape = "mesh"\nfile = "rock.stl"\npos = [1000, 0, 0]\nscale = {scale}\n',
        "obstacles[0].scale",
        expected,
    )


def test_edited_mesh_file_is_read_again(tmp_path):
    text = BASE + '[[obstacles]]\nshape = "mesh"\nfile = "rock.stl"\npos = [2, 0, 0]\n'
    box_mesh(tmp_path, extents=(1, 1, 1))
    first = load_scene(write(tmp_path, text)).obstacles[0].vertices_world()
    trimesh.creation.icosphere(subdivisions=1).export(tmp_path / "rock.stl")
    second = load_scene(write(tmp_path, text)).obstacles[0].vertices_world()
    assert len(first) == 8 and len(second) > 8


# --------------------------------------------------------------------------------------
# Footsteps, pushes, model error.


@pytest.mark.parametrize(
    ("body", "key", "expected"),
    [
        ('foot = "middle"\npose = [0, 0, 0]\n', "footsteps[0].foot", "left, right"),
        ("pose = [0, 0, 0]\n", "footsteps[0].foot", "missing"),
        ('foot = "left"\n', "footsteps[0].pose", "missing"),
        ('foot = "left"\npose = [0, 0]\n', "footsteps[0].pose", "[x, y, yaw]"),
        ('foot = "left"\npose = [0, 0, 0]\nclearance = -0.01\n', "footsteps[0].clearance", ">= 0"),
        ('foot = "left"\npose = [0, 0, 0]\nclearance = 0.6\n', "footsteps[0].clearance", "<= 0.5"),
    ],
)
def test_bad_footstep(tmp_path, body, key, expected):
    scene_error(write(tmp_path, BASE + "[[footsteps]]\n" + body), key, expected)


@pytest.mark.parametrize(
    ("body", "key", "expected"),
    [
        ("time = -1\nforce = [1, 0, 0]\nduration = 1\n", "pushes[0].time", ">= 0 s"),
        ("time = 1\nforce = [2001, 0, 0]\nduration = 1\n", "pushes[0].force[0]", "<= 2000 N"),
        ("time = 1\nforce = [0, 0, -2500]\nduration = 1\n", "pushes[0].force[2]", ">= -2000 N"),
        ("time = 1\nforce = [1, 0]\nduration = 1\n", "pushes[0].force", "[fx, fy, fz]"),
        ("time = 1\nforce = [1, 0, 0]\nduration = 0\n", "pushes[0].duration", "> 0 s"),
        ("time = 1\nforce = [1, 0, 0]\nduration = 6\n", "pushes[0].duration", "<= 5 s"),
        ("force = [1, 0, 0]\nduration = 1\n", "pushes[0].time", "missing"),
    ],
)
def test_bad_push(tmp_path, body, key, expected):
    scene_error(write(tmp_path, BASE + "[[pushes]]\n" + body), key, expected)


@pytest.mark.parametrize(
    ("value", "expected"),
    [("0.3", ">= 0.5"), ("2.5", "<= 2"), ("0", ">= 0.5"), ("true", "boolean")],
)
def test_bad_model_error(tmp_path, value, expected):
    text = BASE + f"[model_error]\nupper_body_mass_scale = {value}\n"
    scene_error(write(tmp_path, text), "model_error.upper_body_mass_scale", expected)


def test_empty_model_error_table_keeps_default(tmp_path):
    scene = load_scene(write(tmp_path, BASE + "[model_error]\n"))
    assert scene.model_error.upper_body_mass_scale == 1.0


# --------------------------------------------------------------------------------------
# Obstacles at the start pose. The standing footprint is 0.30 m along the heading and
# 0.40 m across it, from the floor to 1.8 m.


@pytest.mark.parametrize(
    "body",
    [
        'shape = "box"\nsize = [0.1, 0.1, 0.1]\npos = [0, 0, 0.05]\n',
        'shape = "box"\nsize = [0.1, 0.1, 0.1]\npos = [0.19, 0.24, 0.05]\n',  # corner clips
        'shape = "box"\nsize = [0.5, 0.02, 0.02]\npos = [0.35, 0.0, 0.01]\nyaw = 0.2\n',
        'shape = "box"\nsize = [10, 10, 0.1]\npos = [0, 0, 1.75]\n',  # ceiling at head height
        'shape = "sphere"\nradius = 0.1\npos = [0.2, 0.0, 0.1]\n',
        'shape = "cylinder"\nradius = 0.05\nlength = 0.2\npos = [0.0, 0.24, 0.1]\n',
        'shape = "cylinder"\nradius = 0.02\nlength = 2.0\naxis = [1, 0, 0]\n'
        "pos = [0.0, 0.0, 0.5]\n",
        'shape = "capsule"\nradius = 0.05\nlength = 1.0\naxis = [0, 1, 0]\npos = [0.19, 0, 0.1]\n',
        'shape = "mesh"\nfile = "rock.stl"\nscale = 0.2\npos = [0.24, 0.0, 0.1]\n',
    ],
    ids=[
        "box-centre",
        "box-corner",
        "box-yawed",
        "ceiling",
        "sphere",
        "cylinder",
        "lying-cylinder",
        "lying-capsule",
        "mesh",
    ],
)
def test_obstacle_overlapping_start(tmp_path, body):
    box_mesh(tmp_path)
    obstacle_error(
        tmp_path, body, "obstacles[0]", "overlaps the robot's standing footprint", "start.pose"
    )


@pytest.mark.parametrize(
    "body",
    [
        'shape = "box"\nsize = [0.1, 0.1, 0.1]\npos = [0.21, 0.0, 0.05]\n',  # 1 cm in front
        'shape = "box"\nsize = [0.1, 0.1, 0.1]\npos = [0.2, 0.25, 0.05]\n',  # touches a corner
        'shape = "box"\nsize = [10, 10, 0.1]\npos = [0, 0, 1.85]\n',  # ceiling just above
        'shape = "box"\nsize = [10, 10, 0.1]\npos = [0, 0, -0.05]\n',  # a floor slab below
        # A sphere near the corner (0.15, 0.2): its bounding square overlaps, it does not.
        'shape = "sphere"\nradius = 0.12\npos = [0.25, 0.3, 0.12]\n',
        'shape = "cylinder"\nradius = 0.05\nlength = 0.2\npos = [0.0, 0.26, 0.1]\n',
        # Tilted 45 degrees: its footprint hull reaches x = 0.1 + 0.1 * 0.707 + 0.05 * 0.707.
        'shape = "cylinder"\nradius = 0.05\nlength = 0.2\naxis = [1, 0, 1]\n'
        "pos = [0.27, 0.0, 0.5]\n",
        'shape = "capsule"\nradius = 0.05\nlength = 1.0\naxis = [0, 1, 0]\npos = [0.21, 0, 0.1]\n',
        'shape = "mesh"\nfile = "rock.stl"\nscale = 0.2\npos = [0.26, 0.0, 0.1]\n',
    ],
    ids=[
        "box-front",
        "box-touching",
        "ceiling-above",
        "slab-below",
        "sphere-near-corner",
        "cylinder",
        "tilted-cylinder",
        "lying-capsule",
        "mesh",
    ],
)
def test_obstacle_next_to_start_is_fine(tmp_path, body):
    box_mesh(tmp_path)
    load_scene(write(tmp_path, BASE + "[[obstacles]]\n" + body))


def test_start_rectangle_follows_the_start_yaw(tmp_path):
    # A thin post 0.18 m ahead along x: outside the 0.15 m half-length when facing +x,
    # inside the 0.20 m half-width when facing +y.
    body = '[[obstacles]]\nshape = "box"\nsize = [0.02, 0.02, 1.0]\npos = [0.18, 0.0, 0.5]\n'
    load_scene(write(tmp_path, BASE + body))
    turned = BASE.replace("pose = [0.0, 0.0, 0.0]", "pose = [0.0, 0.0, 1.5707963267948966]")
    scene_error(write(tmp_path, turned + body), "obstacles[0]", "overlaps")


def test_start_rectangle_follows_the_start_position(tmp_path):
    body = '[[obstacles]]\nshape = "sphere"\nradius = 0.1\npos = [3.0, 2.0, 0.1]\n'
    load_scene(write(tmp_path, BASE + body))
    moved = BASE.replace("pose = [0.0, 0.0, 0.0]", "pose = [3.0, 2.1, 0.0]")
    scene_error(write(tmp_path, moved + body), "obstacles[0]", "overlaps")


def test_yawed_tilted_capsule_footprint():
    # Axis along +x rotated by yaw 90 degrees lies along +y in the world.
    capsule = Obstacle(
        name="bar",
        shape="capsule",
        pos=(0.0, 0.5, 0.1),
        yaw=math.pi / 2,
        radius=0.05,
        length=0.8,
        axis=(1.0, 0.0, 0.0),
    )
    np.testing.assert_allclose(capsule.axis_world(), [0.0, 1.0, 0.0], atol=1e-12)
    stance = footprint.stance_rectangle(0.0, 0.0, 0.0)
    # Nearest end cap centre at y = 0.1, so the capsule reaches y = 0.05 < 0.2: overlap.
    assert capsule.intersects_vertical_prism(stance, 0.0, 1.8)
    far = dataclasses.replace(capsule, pos=(0.0, 0.66, 0.1))  # reaches y = 0.21
    assert not far.intersects_vertical_prism(stance, 0.0, 1.8)


# --------------------------------------------------------------------------------------
# Footprint geometry against brute force, over random inputs.


def _inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Points strictly inside a counter-clockwise convex polygon. # (n,) bool"""
    inside = np.ones(len(points), dtype=bool)
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        cross = (b[0] - a[0]) * (points[:, 1] - a[1]) - (b[1] - a[1]) * (points[:, 0] - a[0])
        inside &= cross > 1e-12
    return inside


def test_rectangle_overlap_matches_sampling():
    rng = np.random.default_rng(0)
    grid = np.stack(np.meshgrid(np.linspace(-2, 2, 161), np.linspace(-2, 2, 161)), -1)
    grid = grid.reshape(-1, 2)
    disagreements = 0
    for _ in range(200):
        a = footprint.rectangle_corners(
            rng.uniform(-1, 1, 2), rng.uniform(-3, 3), *rng.uniform(0.1, 1.0, 2)
        )
        b = footprint.rectangle_corners(
            rng.uniform(-1, 1, 2), rng.uniform(-3, 3), *rng.uniform(0.1, 1.0, 2)
        )
        sampled = bool(np.any(_inside(grid, a) & _inside(grid, b)))
        sat = footprint.convex_polygons_overlap(a, b)
        assert sat or not sampled  # a shared sample point proves overlap
        disagreements += sat != sampled  # slivers thinner than the 2.5 cm grid
    assert disagreements <= 5


def test_segment_polygon_distance_matches_sampling():
    rng = np.random.default_rng(1)
    for _ in range(100):
        polygon = footprint.rectangle_corners(
            rng.uniform(-1, 1, 2), rng.uniform(-3, 3), *rng.uniform(0.1, 1.0, 2)
        )
        a, b = rng.uniform(-2, 2, (2, 2))
        t = np.linspace(0.0, 1.0, 2001)[:, None]
        segment = a + t * (b - a)  # (2001, 2)
        if np.any(_inside(segment, polygon)):
            brute = 0.0
        else:  # nearest point on any polygon edge, over all samples
            edges_a, edges_b = polygon, np.roll(polygon, -1, axis=0)  # (4, 2) each
            d = edges_b - edges_a
            rel = segment[:, None, :] - edges_a[None]  # (2001, 4, 2)
            u = np.clip(np.einsum("nkj,kj->nk", rel, d) / np.einsum("kj,kj->k", d, d), 0, 1)
            brute = float(np.min(np.linalg.norm(rel - u[..., None] * d, axis=-1)))
        distance = footprint.segment_polygon_distance(a, b, polygon)
        assert distance == pytest.approx(brute, abs=2e-3)


def test_convex_hull_2d():
    rng = np.random.default_rng(2)
    points = rng.uniform(-1, 1, (200, 2))
    hull = footprint.convex_hull_2d(points)
    assert not np.any(_inside(hull, hull))  # hull vertices are not interior
    edges = np.roll(hull, -1, axis=0) - hull
    cross = (
        edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
        - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    )
    assert np.all(cross > 0)  # strictly convex, counter-clockwise
    for i in range(len(hull)):  # every input point is on the inner side of every edge
        a, b = hull[i], hull[(i + 1) % len(hull)]
        side = (b[0] - a[0]) * (points[:, 1] - a[1]) - (b[1] - a[1]) * (points[:, 0] - a[0])
        assert np.all(side >= -1e-12)
    collinear = footprint.convex_hull_2d(np.array([[0, 0], [1, 1], [2, 2], [0.5, 0.5]]))
    np.testing.assert_allclose(collinear, [[0, 0], [2, 2]])
