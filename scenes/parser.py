"""The TOML parser of scene files: every key checked, every error naming its key path.

The format is described in :mod:`scenes.scene_file`. :class:`SceneParser` turns the dict
that ``tomllib`` returns into a :class:`scenes.model.Scene`; a failure is a
:class:`SceneError` naming the source, the key path and the valid alternatives.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any, NoReturn

import numpy as np

from scenes import footprint
from scenes.exceptions import SceneError
from scenes.limits import (
    ANY_NUMBER,
    CLEARANCE_RANGE,
    COMMAND_TIME_RANGE,
    DEFAULT_STEP_TIME_S,
    MASS_SCALE_RANGE,
    MAX_OBSTACLE_SIZE_M,
    MAX_OBSTACLE_SPEED_MPS,
    MAX_STAIRS_STEPS,
    POSITION_RANGE,
    PUSH_DURATION_RANGE,
    PUSH_FORCE_RANGE,
    PUSH_TIME_RANGE,
    RISE_RANGE,
    SCALE_RANGE,
    SIZE_RANGE,
    STEP_TIME_RANGE,
    VELOCITY_RANGE,
    Range,
)
from scenes.mesh import load_mesh
from scenes.model import (
    EXPECTATIONS,
    FEET,
    NAME_SCOPE_SEPARATOR,
    RESERVED_OBSTACLE_NAMES,
    SHAPES,
    Command,
    Footstep,
    ModelError,
    Obstacle,
    Pose2D,
    Push,
    Scene,
    folder_name_problem,
)
from scenes.stairs import DEFAULT_LANDING_M, Stairs

TOP_LEVEL_KEYS = (
    "name",
    "description",
    "seed",
    "start",
    "goal",
    "walking",
    "obstacles",
    "footsteps",
    "pushes",
    "model_error",
    "commands",
)
START_KEYS = ("pose",)
GOAL_KEYS = ("pose", "velocity", "expect")
WALKING_KEYS = ("step_time",)
OBSTACLE_COMMON_KEYS = ("name", "shape", "pos", "yaw")
OBSTACLE_MOTION_KEYS = ("velocity",)  # any shape; listed after the shape's own keys
SHAPE_KEYS = {
    "box": ("size", "walkable"),
    "cylinder": ("radius", "length", "axis"),
    "sphere": ("radius",),
    "capsule": ("radius", "length", "axis"),
    "mesh": ("file", "scale"),
}
SHAPE_REQUIRED_KEYS = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("file",),
}
#: The keys of a ``shape = "stairs"`` table (`scenes.stairs`); it does not move.
STAIRS_KEYS = ("name", "shape", "pos", "yaw", "steps", "rise", "run", "width", "landing")
STAIRS_REQUIRED_KEYS = ("steps", "rise", "run", "width", "pos")
#: Every shape a scene file may name: the obstacles' and ``stairs`` (a flight of boxes).
FILE_SHAPES = (*SHAPES, "stairs")
FOOTSTEP_KEYS = ("foot", "pose", "clearance")
PUSH_KEYS = ("time", "force", "duration")
MODEL_ERROR_KEYS = ("upper_body_mass_scale",)
COMMAND_KEYS = ("time", "goal", "velocity")


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value: Any) -> str:
    names = {
        bool: "boolean",
        str: "string",
        int: "integer",
        float: "float",
        list: "array",
        dict: "table",
    }
    return names.get(type(value), type(value).__name__)


class SceneParser:
    """Validates one scene dict; every failure names ``source`` and a key path."""

    def __init__(self, source: str, folder: pathlib.Path):
        self.source = source
        self.folder = folder

    def fail(self, key: str, problem: str) -> NoReturn:
        raise SceneError(problem, self.source, key or None)

    @contextmanager
    def at(self, key: str) -> Iterator[None]:
        """Give errors raised by dataclass ``__post_init__`` the source and a key path."""
        try:
            yield
        except SceneError as err:
            if err.source is not None:
                raise
            raise SceneError(err.problem, self.source, key or None) from err

    # Generic values.

    def table(self, value: Any, key: str, allowed: tuple[str, ...], what: str) -> dict:
        if not isinstance(value, Mapping):
            self.fail(key, f"must be a table, got {_type_name(value)} {_short(value)}")
        for k in value:
            if k not in allowed:
                name = k if str(k).isprintable() else repr(k)  # a line break stays one line
                self.fail(
                    f"{key}.{name}" if key else name,
                    f"unknown key; allowed keys {what}: {', '.join(allowed)}",
                )
        return dict(value)

    def required(self, table: dict, key: str, name: str) -> Any:
        if name not in table:
            self.fail(f"{key}.{name}" if key else name, "missing required key")
        return table[name]

    def array_of_tables(self, value: Any, key: str) -> list:
        if not isinstance(value, list):
            self.fail(
                key,
                f"must be an array of tables ([[{key}]]), got {_type_name(value)} {_short(value)}",
            )
        return value

    def number(self, value: Any, key: str, rng: Range = ANY_NUMBER) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be a number, got {_type_name(value)} {_short(value)}")
        problem = rng.problem(float(value))
        if problem:
            self.fail(key, problem)
        return float(value)

    def vector(self, value: Any, key: str, n: int, form: str, rng: Range = ANY_NUMBER) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            self.fail(key, f"must be {form} ({n} numbers), got {_short(value)}")
        return tuple(self.number(v, f"{key}[{i}]", rng) for i, v in enumerate(value))

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            self.fail(key, f"must be a string, got {_type_name(value)} {_short(value)}")
        return value

    def pose(self, value: Any, key: str) -> Pose2D:
        x, y, yaw = self.vector(value, key, 3, "[x, y, yaw] in [m, m, rad]")
        for i, v in enumerate((x, y)):
            problem = POSITION_RANGE.problem(v)
            if problem:
                self.fail(f"{key}[{i}]", problem)
        return Pose2D(x, y, yaw)

    # Scene parts.

    def scene(self, data: Any, default_name: str, path: pathlib.Path | None) -> Scene:
        """The whole scene; parts are checked in file-format order, so the first bad key wins."""
        data = self.table(data, "", TOP_LEVEL_KEYS, "at the top level")
        name, description, seed = self.header(data, default_name)
        start, goal, velocity, expect = self.start_and_goal(data)
        t_min, t_max = self.step_times(data.get("walking", {}))
        obstacles = self.obstacles(data.get("obstacles", []), start)
        footsteps = self.items(data, "footsteps", self.footstep)
        pushes = self.items(data, "pushes", self.push)
        model_error = self.model_error(data.get("model_error", {}))
        commands = self.items(data, "commands", self.command)
        with self.at(""):
            return Scene(
                name=name,
                description=description,
                seed=seed,
                path=path,
                start=start,
                goal=goal,
                velocity_mps=velocity,
                step_time_min_s=t_min,
                step_time_max_s=t_max,
                obstacles=obstacles,
                footsteps=footsteps,
                pushes=pushes,
                model_error=model_error,
                expect=expect,
                commands=commands,
            )

    def header(self, data: dict, default_name: str) -> tuple[str, str, int]:
        """The top-level name, description and seed."""
        name = default_name
        if "name" in data:
            name = self.string(data["name"], "name")
            if not name.strip():
                self.fail("name", "must not be empty")
            if folder_name_problem(name):
                self.fail("name", f"{name!r} {folder_name_problem(name)}")
        description = self.string(data.get("description", ""), "description")
        if "\n" in description or "\r" in description:
            self.fail("description", "must be one line")
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            self.fail("seed", f"must be an integer, got {_type_name(seed)} {_short(seed)}")
        if seed < 0:
            self.fail("seed", f"must be >= 0, got {seed}")
        return name, description, seed

    def start_and_goal(self, data: dict) -> tuple[Pose2D, Pose2D, float, str]:
        """[start] and [goal]: start pose, goal pose, desired speed [m/s], expectation."""
        for table_name in ("start", "goal"):
            if table_name not in data:
                self.fail(table_name, f"missing required table [{table_name}]")
        start_table = self.table(data["start"], "start", START_KEYS, "in [start]")
        start = self.pose(self.required(start_table, "start", "pose"), "start.pose")
        goal_table = self.table(data["goal"], "goal", GOAL_KEYS, "in [goal]")
        goal = self.pose(self.required(goal_table, "goal", "pose"), "goal.pose")
        velocity = self.number(
            self.required(goal_table, "goal", "velocity"), "goal.velocity", VELOCITY_RANGE
        )
        expect = "reached"
        if "expect" in goal_table:
            expect = self.string(goal_table["expect"], "goal.expect")
            if expect not in EXPECTATIONS:
                self.fail(
                    "goal.expect", f"unknown expectation {expect!r}; valid: {list(EXPECTATIONS)}"
                )
        return start, goal, velocity, expect

    def step_times(self, value: Any) -> tuple[float, float]:
        """[walking]: T_step,min and T_step,max in [s]."""
        walking = self.table(value, "walking", WALKING_KEYS, "in [walking]")
        t_min, t_max = DEFAULT_STEP_TIME_S
        if "step_time" in walking:
            t_min, t_max = self.vector(
                walking["step_time"],
                "walking.step_time",
                2,
                "[T_step,min, T_step,max] in [s]",
                STEP_TIME_RANGE,
            )
            if t_min > t_max:
                self.fail(
                    "walking.step_time",
                    f"T_step,min {t_min:g} s is above T_step,max {t_max:g} s; "
                    "write [min, max] with min <= max",
                )
        return t_min, t_max

    def items(self, data: dict, name: str, parse: Callable[[Any, str], Any]) -> tuple:
        """Every table of the array of tables ``[[name]]``, each parsed as ``name[i]``."""
        items = self.array_of_tables(data.get(name, []), name)
        return tuple(parse(item, f"{name}[{i}]") for i, item in enumerate(items))

    def model_error(self, value: Any) -> ModelError:
        """[model_error]."""
        table = self.table(value, "model_error", MODEL_ERROR_KEYS, "in [model_error]")
        return ModelError(
            self.number(
                table.get("upper_body_mass_scale", 1.0),
                "model_error.upper_body_mass_scale",
                MASS_SCALE_RANGE,
            )
        )

    def obstacles(self, value: Any, start: Pose2D) -> tuple[Obstacle, ...]:
        items = self.array_of_tables(value, "obstacles")
        obstacles: list[Obstacle] = []
        first_key: dict[str, str] = {}
        stance = footprint.stance_rectangle(start.x, start.y, start.yaw)
        parts = []
        for i, item in enumerate(items):
            key = f"obstacles[{i}]"
            if isinstance(item, Mapping) and item.get("shape") == "stairs":
                parts += [(key, box) for box in self.stairs(item, key, f"obstacle_{i}").boxes()]
            else:
                parts.append((key, self.obstacle(item, key, default_name=f"obstacle_{i}")))
        for key, obstacle in parts:
            if obstacle.name in RESERVED_OBSTACLE_NAMES:
                self.fail(
                    f"{key}.name",
                    f"obstacle name {obstacle.name!r} is reserved "
                    f"(reserved names: {', '.join(RESERVED_OBSTACLE_NAMES)})",
                )
            if obstacle.name in first_key:
                self.fail(
                    f"{key}.name",
                    f"duplicate obstacle name {obstacle.name!r}, "
                    f"also used by {first_key[obstacle.name]}",
                )
            first_key[obstacle.name] = key
            if obstacle.intersects_vertical_prism(stance, 0.0, footprint.STANCE_HEIGHT_M):
                self.fail(
                    key,
                    f"obstacle {obstacle.name!r} ({obstacle.shape}) overlaps the robot's "
                    f"standing footprint at start.pose [{start.x:g}, {start.y:g}, "
                    f"{start.yaw:g}] ({footprint.STANCE_LENGTH_M:g} m long x "
                    f"{footprint.STANCE_WIDTH_M:g} m wide, 0 to "
                    f"{footprint.STANCE_HEIGHT_M:g} m high); move the obstacle or the start",
                )
            obstacles.append(obstacle)
        return tuple(obstacles)

    def obstacle(self, value: Any, key: str, default_name: str) -> Obstacle:
        if not isinstance(value, Mapping):
            self.fail(key, f"must be a table, got {_type_name(value)} {_short(value)}")
        shapes = ", ".join(FILE_SHAPES)
        if "shape" not in value:
            self.fail(f"{key}.shape", f"missing required key; one of: {shapes}")
        shape = self.string(value["shape"], f"{key}.shape")
        if shape not in SHAPES:
            self.fail(f"{key}.shape", f"unknown shape {shape!r}; valid shapes: {shapes}")
        allowed = OBSTACLE_COMMON_KEYS + SHAPE_KEYS[shape] + OBSTACLE_MOTION_KEYS
        table = self.table(value, key, allowed, f"for a {shape}")
        for name in SHAPE_REQUIRED_KEYS[shape] + ("pos",):
            self.required(table, key, name)

        name = self.obstacle_name(table, key, default_name)
        fields: dict[str, Any] = {
            "name": name,
            "shape": shape,
            "pos": self.vector(table["pos"], f"{key}.pos", 3, "[x, y, z] in [m]", POSITION_RANGE),
            "yaw": self.number(table.get("yaw", 0.0), f"{key}.yaw"),
        }
        if "velocity" in table:
            fields["velocity"] = self.obstacle_velocity(table["velocity"], f"{key}.velocity")
        if "walkable" in table:
            fields["walkable"] = self.boolean(table["walkable"], f"{key}.walkable")
            if fields["walkable"] and "velocity" in fields and any(fields["velocity"]):
                self.fail(f"{key}.walkable", "a moving box cannot be walkable; drop velocity")
        if shape == "box":
            fields["size"] = self.vector(
                table["size"], f"{key}.size", 3, "full extents [x, y, z] in [m]", SIZE_RANGE
            )
        if shape in ("cylinder", "capsule", "sphere"):
            fields["radius"] = self.number(table["radius"], f"{key}.radius", SIZE_RANGE)
        if shape in ("cylinder", "capsule"):
            fields["length"] = self.number(table["length"], f"{key}.length", SIZE_RANGE)
            if "axis" in table:
                axis = self.vector(table["axis"], f"{key}.axis", 3, "[x, y, z]")
                if not any(axis):
                    self.fail(f"{key}.axis", "must be non-zero, got [0, 0, 0]")
                fields["axis"] = axis
        if shape == "mesh":
            fields["mesh_file"] = self.mesh_file(table["file"], f"{key}.file")
            if "scale" in table:
                fields["scale"] = self.scale(table["scale"], f"{key}.scale")
        with self.at(key):
            obstacle = Obstacle(**fields)
        if shape == "mesh":
            vertices = obstacle.vertices_world()
            extent = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
            if extent > MAX_OBSTACLE_SIZE_M:
                self.fail(
                    f"{key}.scale",
                    f"the scaled mesh is {extent:g} m across, over the "
                    f"{MAX_OBSTACLE_SIZE_M:g} m limit",
                )
        return obstacle

    def obstacle_name(self, table: dict, key: str, default_name: str) -> str:
        if "name" not in table:
            return default_name
        name = self.string(table["name"], f"{key}.name")
        if not name.strip():
            self.fail(f"{key}.name", "must not be empty")
        if NAME_SCOPE_SEPARATOR in name:
            self.fail(
                f"{key}.name",
                f"obstacle name {name!r} contains {NAME_SCOPE_SEPARATOR!r}, which MuJoCo "
                "and the recording keep for their name scopes",
            )
        return name

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {_type_name(value)} {_short(value)}")
        return value

    def stairs(self, value: dict, key: str, default_name: str) -> Stairs:
        """A ``shape = "stairs"`` table (`scenes.stairs.Stairs`)."""
        table = self.table(value, key, STAIRS_KEYS, "for stairs")
        for name in STAIRS_REQUIRED_KEYS:
            self.required(table, key, name)
        name = self.obstacle_name(table, key, default_name)
        steps = table["steps"]
        if (
            isinstance(steps, bool)
            or not isinstance(steps, int)
            or not 1 <= steps <= MAX_STAIRS_STEPS
        ):
            self.fail(
                f"{key}.steps",
                f"must be a whole number of steps from 1 to {MAX_STAIRS_STEPS}, "
                f"got {_short(steps)}",
            )
        pos = self.vector(table["pos"], f"{key}.pos", 3, "[x, y, 0] in [m]", POSITION_RANGE)
        if pos[2] != 0.0:
            self.fail(
                f"{key}.pos",
                f"the bottom step's front edge stands on the floor: [x, y, 0], got z = {pos[2]:g}",
            )
        with self.at(key):
            return Stairs(
                name=name,
                pos=pos,
                yaw=self.number(table.get("yaw", 0.0), f"{key}.yaw"),
                steps=steps,
                rise_m=self.number(table["rise"], f"{key}.rise", RISE_RANGE),
                run_m=self.number(table["run"], f"{key}.run", SIZE_RANGE),
                width_m=self.number(table["width"], f"{key}.width", SIZE_RANGE),
                landing_m=self.number(
                    table.get("landing", DEFAULT_LANDING_M), f"{key}.landing", SIZE_RANGE
                ),
            )

    def obstacle_velocity(self, value: Any, key: str) -> tuple[float, float]:
        velocity = self.vector(value, key, 2, "[vx, vy] in [m/s]")
        speed = math.hypot(*velocity)
        if speed > MAX_OBSTACLE_SPEED_MPS:
            self.fail(
                key,
                f"speed |v| = {speed:g} m/s is too fast; must be <= "
                f"{MAX_OBSTACLE_SPEED_MPS:g} m/s (write [vx, vy] in [m/s])",
            )
        return velocity

    def scale(self, value: Any, key: str) -> tuple[float, float, float]:
        if isinstance(value, list):
            return self.vector(value, key, 3, "a number or [sx, sy, sz]", SCALE_RANGE)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(
                key,
                f"must be a number or [sx, sy, sz], got {_type_name(value)} {_short(value)}",
            )
        s = self.number(value, key, SCALE_RANGE)
        return (s, s, s)

    def mesh_file(self, value: Any, key: str) -> pathlib.Path:
        text = self.string(value, key)
        if not text:
            self.fail(key, "must not be empty")
        folder = self.folder.resolve()
        path = (folder / text).resolve()
        if not path.is_relative_to(folder):
            self.fail(
                key,
                f"mesh file {text!r} resolves to {path}, outside the scene's folder {folder}",
            )
        if not path.is_file():
            available = sorted(
                str(p.relative_to(folder))
                for p in folder.rglob("*")
                if p.suffix.lower() in (".stl", ".obj", ".ply", ".off", ".glb", ".gltf")
            )[:20]
            self.fail(
                key,
                f"mesh file {text!r} does not exist ({path}); mesh files in {folder}: {available}",
            )
        try:
            load_mesh(path)
        except SceneError as err:
            raise SceneError(
                f"trimesh cannot load {path.name} as a mesh with faces: {err.problem}",
                self.source,
                key,
            ) from err
        except Exception as err:
            # trimesh's loaders raise many types depending on the format (ValueError,
            # struct.error, KeyError, ...); the type and message are kept and chained.
            raise SceneError(
                f"trimesh cannot load {path.name} as a mesh with faces: "
                f"{type(err).__name__}: {err}",
                self.source,
                key,
            ) from err
        return path

    def footstep(self, value: Any, key: str) -> Footstep:
        table = self.table(value, key, FOOTSTEP_KEYS, "in [[footsteps]]")
        foot = self.string(self.required(table, key, "foot"), f"{key}.foot")
        if foot not in FEET:
            self.fail(f"{key}.foot", f"unknown foot {foot!r}; valid feet: {', '.join(FEET)}")
        pose = self.pose(self.required(table, key, "pose"), f"{key}.pose")
        clearance = None
        if "clearance" in table:
            clearance = self.number(table["clearance"], f"{key}.clearance", CLEARANCE_RANGE)
        with self.at(key):
            return Footstep(foot=foot, pose=pose, clearance_m=clearance)

    def push(self, value: Any, key: str) -> Push:
        table = self.table(value, key, PUSH_KEYS, "in [[pushes]]")
        time_s = self.number(self.required(table, key, "time"), f"{key}.time", PUSH_TIME_RANGE)
        force = self.vector(
            self.required(table, key, "force"),
            f"{key}.force",
            3,
            "[fx, fy, fz] in [N]",
            PUSH_FORCE_RANGE,
        )
        duration = self.number(
            self.required(table, key, "duration"), f"{key}.duration", PUSH_DURATION_RANGE
        )
        with self.at(key):
            return Push(time_s=time_s, force_n=force, duration_s=duration)

    def command(self, value: Any, key: str) -> Command:
        table = self.table(value, key, COMMAND_KEYS, "in [[commands]]")
        time_s = self.number(self.required(table, key, "time"), f"{key}.time", COMMAND_TIME_RANGE)
        if "goal" not in table and "velocity" not in table:
            self.fail(
                key,
                "a command needs goal = [x, y, yaw] (in [m, m, rad]), velocity (desired mean "
                f"speed {VELOCITY_RANGE.text()}) or both",
            )
        goal = None
        if "goal" in table:
            goal = self.pose(table["goal"], f"{key}.goal")
        velocity = None
        if "velocity" in table:
            velocity = self.number(table["velocity"], f"{key}.velocity", VELOCITY_RANGE)
        with self.at(key):
            return Command(time_s=time_s, goal=goal, velocity_mps=velocity)
