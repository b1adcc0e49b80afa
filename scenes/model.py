"""The scene's data model: validated, frozen dataclasses of poses, obstacles and events.

Built by the TOML parser (:mod:`scenes.parser`) or directly in code; each ``__post_init__``
checks its fields, so a scene built in code is as valid as one read from a file.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from scenes.exceptions import SceneError
from scenes.geometry import ObstacleGeometry
from scenes.limits import (
    ANY_NUMBER,
    CLEARANCE_RANGE,
    COMMAND_TIME_RANGE,
    DEFAULT_STEP_TIME_S,
    MASS_SCALE_RANGE,
    MAX_OBSTACLE_SPEED_MPS,
    POSITION_RANGE,
    PUSH_DURATION_RANGE,
    PUSH_FORCE_RANGE,
    PUSH_TIME_RANGE,
    SCALE_RANGE,
    SIZE_RANGE,
    STEP_TIME_RANGE,
    VELOCITY_RANGE,
    check_number,
    check_vector,
)

SHAPES = ("box", "cylinder", "sphere", "capsule", "mesh")
FEET = ("left", "right")
#: "floor" is the floor's geom, "world" MuJoCo's world body.
RESERVED_OBSTACLE_NAMES = ("floor", "world")
#: Not in an obstacle's name: MuJoCo's (dm_control's) and the recording's name scopes.
NAME_SCOPE_SEPARATOR = "/"
EXPECTATIONS = ("reached", "unreachable")


def folder_name_problem(name: str) -> str | None:
    """What keeps a scene's name from naming its output folder (`outputs/<name>/`, also
    `lola suite`'s and `lola bench`'s), or None: the folder must stay inside."""
    if "/" in name or name in (".", ".."):
        return (
            "must name a folder inside outputs/ (the default output folder "
            "outputs/<name>/): no '/', not '.' or '..'"
        )
    return None


# Optional Obstacle fields that each shape needs (all others must stay None).
_SHAPE_FIELDS = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("mesh_file",),
}
_VERTICAL = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Pose2D:
    """A horizontal pose.

    Attributes:
        x: Position along world x in [m].
        y: Position along world y in [m].
        yaw: Heading about world z in [rad], 0 along +x.
    """

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            object.__setattr__(
                self, name, check_number("Pose2D", name, getattr(self, name), ANY_NUMBER)
            )


@dataclass(frozen=True)
class Obstacle(ObstacleGeometry):
    """A rigid obstacle, fixed in the world or moving at a constant velocity.

    Frames: ``pos`` is the obstacle's centre in world coordinates [m] (for a mesh: where
    the mesh file's origin goes; the mesh is not re-centred). ``yaw`` [rad] rotates the
    obstacle about the world z axis through ``pos``. For cylinders and capsules ``axis`` is
    the symmetry axis given in world coordinates *before* the yaw is applied, so the world
    axis is ``Rz(yaw) @ axis``; with the default vertical axis the yaw has no effect. For
    meshes, a vertex ``v`` of the file goes to ``pos + Rz(yaw) @ (scale * v)``.

    Motion: ``pos`` is where the obstacle is at sim time 0; it translates at the constant
    horizontal ``velocity`` (no rotation), so at time ``t`` it is at :meth:`pos_at` and
    :meth:`at_time` gives that snapshot as an obstacle of its own.

    Attributes:
        name: Unique name in the scene; "floor" is reserved.
        shape: One of :data:`SHAPES`.
        pos: Centre in [m], world.
        yaw: Rotation about world z in [rad].
        size: Box full extents (x, y, z) in [m], in the box's yawed frame; box only.
        radius: Radius in [m]; cylinder, capsule and sphere.
        length: Cylinder full height, or capsule distance between its cap centres, in [m].
        axis: Unit symmetry axis of a cylinder or capsule (normalised on construction).
        mesh_file: Absolute, resolved path of the mesh file; mesh only.
        scale: Per-axis scale of the mesh file's vertices (unitless).
        velocity: Constant horizontal velocity (vx, vy) in [m/s], world; (0, 0) is static;
            its magnitude is at most :data:`MAX_OBSTACLE_SPEED_MPS`.
        walkable: The top face is a surface to stand on (a static box only; the treads and
            landing of `scenes.stairs.Stairs`). It stays an obstacle for every other part of
            the robot and for the swing; a sole resting on it is standing, not a collision
            (`sim.collision_monitor`), which a sole on any other obstacle is.
    """

    name: str
    shape: str
    pos: tuple[float, float, float]
    yaw: float = 0.0
    size: tuple[float, float, float] | None = None
    radius: float | None = None
    length: float | None = None
    axis: tuple[float, float, float] = _VERTICAL
    mesh_file: pathlib.Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    walkable: bool = False

    def __post_init__(self) -> None:
        owner = f"Obstacle {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise SceneError(f"{owner}: name must be a non-empty string")
        if NAME_SCOPE_SEPARATOR in self.name:
            raise SceneError(f"{owner}: name must not contain {NAME_SCOPE_SEPARATOR!r}")
        if self.shape not in SHAPES:
            raise SceneError(f"{owner}: unknown shape {self.shape!r}; valid shapes: {SHAPES}")
        set_ = object.__setattr__
        set_(self, "pos", check_vector(owner, "pos", self.pos, 3, ANY_NUMBER))
        set_(self, "yaw", check_number(owner, "yaw", self.yaw, ANY_NUMBER))
        uses = _SHAPE_FIELDS[self.shape]
        for name in ("size", "radius", "length", "mesh_file"):
            given = getattr(self, name) is not None
            if given != (name in uses):
                need = "needs" if name in uses else "does not take"
                raise SceneError(f"{owner}: a {self.shape} {need} {name}")
        if self.size is not None:
            set_(self, "size", check_vector(owner, "size", self.size, 3, SIZE_RANGE))
        if self.radius is not None:
            set_(self, "radius", check_number(owner, "radius", self.radius, SIZE_RANGE))
        if self.length is not None:
            set_(self, "length", check_number(owner, "length", self.length, SIZE_RANGE))
        axis = np.array(check_vector(owner, "axis", self.axis, 3, ANY_NUMBER))
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise SceneError(f"{owner}: axis must be non-zero")
        if self.shape not in ("cylinder", "capsule") and tuple(axis) != _VERTICAL:
            raise SceneError(f"{owner}: a {self.shape} does not take axis")
        set_(self, "axis", tuple(float(a) for a in axis / norm))
        set_(self, "scale", check_vector(owner, "scale", self.scale, 3, SCALE_RANGE))
        if self.shape != "mesh" and self.scale != (1.0, 1.0, 1.0):
            raise SceneError(f"{owner}: a {self.shape} does not take scale")
        if self.mesh_file is not None:
            mesh_file = pathlib.Path(self.mesh_file)
            if not mesh_file.is_absolute():
                raise SceneError(f"{owner}: mesh_file must be absolute, got {mesh_file}")
            set_(self, "mesh_file", mesh_file)
        velocity = check_vector(owner, "velocity", self.velocity, 2, ANY_NUMBER)
        speed = math.hypot(*velocity)
        if speed > MAX_OBSTACLE_SPEED_MPS:
            raise SceneError(
                f"{owner}: velocity {list(velocity)} has a speed of {speed:g} m/s; "
                f"|v| must be <= {MAX_OBSTACLE_SPEED_MPS:g} m/s"
            )
        set_(self, "velocity", velocity)
        if not isinstance(self.walkable, bool):
            raise SceneError(f"{owner}: walkable must be true or false, got {self.walkable!r}")
        if self.walkable and (self.shape != "box" or self.moving):
            raise SceneError(
                f"{owner}: only a static box (or the stairs shape) can be walkable, not a "
                f"{'moving ' if self.moving else ''}{self.shape}"
            )

    @property
    def top_z_m(self) -> float:
        """Height of a box's top face [m] (walkable surfaces are boxes)."""
        if self.size is None:
            raise SceneError(f"Obstacle {self.name!r}: a {self.shape} has no flat top")
        return self.pos[2] + 0.5 * self.size[2]

    @property
    def moving(self) -> bool:
        """Whether the obstacle has a non-zero velocity."""
        return self.velocity != (0.0, 0.0)

    def pos_at(self, t_s: float) -> tuple[float, float, float]:
        """Centre at sim time ``t_s`` [s]: ``pos + (vx, vy, 0) t`` in [m], world."""
        vx, vy = self.velocity
        x, y, z = self.pos
        return (x + vx * t_s, y + vy * t_s, z)

    def at_time(self, t_s: float) -> Obstacle:
        """The obstacle where it stands at sim time ``t_s`` [s] (a snapshot: ``pos`` moved to
        :meth:`pos_at`, same velocity); itself when it does not move."""
        if not self.moving:
            return self
        return dataclasses.replace(self, pos=self.pos_at(t_s))


@dataclass(frozen=True)
class Footstep:
    """An explicit footstep.

    Attributes:
        foot: "left" or "right".
        pose: Sole pose on the floor, (x [m], y [m], yaw [rad]).
        clearance_m: Swing height above obstacles in [m], or None for the planner's default.
    """

    foot: str
    pose: Pose2D
    clearance_m: float | None = None

    def __post_init__(self) -> None:
        if self.foot not in FEET:
            raise SceneError(f"Footstep.foot must be one of {FEET}, got {self.foot!r}")
        if not isinstance(self.pose, Pose2D):
            raise SceneError(f"Footstep.pose must be a Pose2D, got {self.pose!r}")
        if self.clearance_m is not None:
            clearance = check_number("Footstep", "clearance_m", self.clearance_m, CLEARANCE_RANGE)
            object.__setattr__(self, "clearance_m", clearance)


@dataclass(frozen=True)
class Push:
    """An external force on the robot's upper body.

    Attributes:
        time_s: Start time after the episode starts in [s].
        force_n: Force (fx, fy, fz) in world coordinates in [N].
        duration_s: How long the force acts in [s].
    """

    time_s: float
    force_n: tuple[float, float, float]
    duration_s: float

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "time_s", check_number("Push", "time_s", self.time_s, PUSH_TIME_RANGE))
        set_(self, "force_n", check_vector("Push", "force_n", self.force_n, 3, PUSH_FORCE_RANGE))
        set_(
            self,
            "duration_s",
            check_number("Push", "duration_s", self.duration_s, PUSH_DURATION_RANGE),
        )


@dataclass(frozen=True)
class ModelError:
    """Deliberate differences between the controller's model and the simulated robot.

    Attributes:
        upper_body_mass_scale: Simulated upper-body mass over modelled mass (unitless).
    """

    upper_body_mass_scale: float = 1.0

    def __post_init__(self) -> None:
        scale = check_number(
            "ModelError", "upper_body_mass_scale", self.upper_body_mass_scale, MASS_SCALE_RANGE
        )
        object.__setattr__(self, "upper_body_mass_scale", scale)


@dataclass(frozen=True)
class Command:
    """A change of the goal and/or the desired speed during the walk.

    The episode applies it before the first step planned at a sim time >= ``time_s``
    (commands in time order; equal times in file order). It stays in force until a later
    command replaces it.

    Attributes:
        time_s: Sim time from which the command holds, in [s], >= 0.
        goal: New goal pose of the point midway between the feet, or None to keep the goal.
        velocity_mps: New desired mean speed v_des in [m/s], in (0, 2], or None to keep it.
    """

    time_s: float
    goal: Pose2D | None = None
    velocity_mps: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "time_s", check_number("Command", "time_s", self.time_s, COMMAND_TIME_RANGE))
        if self.goal is None and self.velocity_mps is None:
            raise SceneError("Command needs a goal, a velocity_mps or both")
        if self.goal is not None and not isinstance(self.goal, Pose2D):
            raise SceneError(f"Command.goal must be a Pose2D or None, got {self.goal!r}")
        if self.velocity_mps is not None:
            set_(
                self,
                "velocity_mps",
                check_number("Command", "velocity_mps", self.velocity_mps, VELOCITY_RANGE),
            )


@dataclass(frozen=True)
class Scene:
    """A validated scene. Variants by ``dataclasses.replace(scene, seed=...)``.

    Attributes:
        name: Scene name (the file's stem unless the file sets one).
        description: One line, possibly empty.
        seed: Random seed, >= 0; a command line ``--seed`` replaces it.
        path: Absolute path of the scene file, or None for a scene built from a dict.
        start: Start pose of the point midway between the feet.
        goal: Goal pose of that point.
        velocity_mps: Desired mean walking speed in [m/s].
        step_time_min_s: Shortest step duration T_step,min in [s].
        step_time_max_s: Longest step duration T_step,max in [s].
        obstacles: Obstacles with unique names.
        footsteps: Explicit footsteps, empty when the planner chooses them.
        pushes: External pushes.
        model_error: Model errors of the simulated robot.
        expect: What `lola run --check` expects: "reached" (default) or "unreachable".
        commands: Changes of the goal or speed during the walk, in file order (the episode
            applies them in time order); ``goal`` and ``velocity_mps`` hold from t = 0.
    """

    name: str
    description: str
    seed: int
    path: pathlib.Path | None
    start: Pose2D
    goal: Pose2D
    velocity_mps: float
    step_time_min_s: float = DEFAULT_STEP_TIME_S[0]
    step_time_max_s: float = DEFAULT_STEP_TIME_S[1]
    obstacles: tuple[Obstacle, ...] = ()
    footsteps: tuple[Footstep, ...] = ()
    pushes: tuple[Push, ...] = ()
    model_error: ModelError = field(default_factory=ModelError)
    expect: str = "reached"
    commands: tuple[Command, ...] = ()

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.expect not in EXPECTATIONS:
            raise SceneError(f"Scene.expect must be one of {EXPECTATIONS}, got {self.expect!r}")
        if not isinstance(self.name, str) or not self.name:
            raise SceneError(f"Scene.name must be a non-empty string, got {self.name!r}")
        if folder_name_problem(self.name):
            raise SceneError(f"Scene.name {self.name!r}: {folder_name_problem(self.name)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SceneError(f"Scene.seed must be an integer >= 0, got {self.seed!r}")
        set_(
            self,
            "velocity_mps",
            check_number("Scene", "velocity_mps", self.velocity_mps, VELOCITY_RANGE),
        )
        t_min = check_number("Scene", "step_time_min_s", self.step_time_min_s, STEP_TIME_RANGE)
        t_max = check_number("Scene", "step_time_max_s", self.step_time_max_s, STEP_TIME_RANGE)
        if t_min > t_max:
            raise SceneError(f"Scene.step_time_min_s {t_min} s is above step_time_max_s {t_max} s")
        set_(self, "step_time_min_s", t_min)
        set_(self, "step_time_max_s", t_max)
        for name in ("obstacles", "footsteps", "pushes", "commands"):
            set_(self, name, tuple(getattr(self, name)))
        for command in self.commands:
            if not isinstance(command, Command):
                raise SceneError(f"Scene.commands must hold Command objects, got {command!r}")
        self._check_positions()
        names = [o.name for o in self.obstacles]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SceneError(f"Scene: duplicate obstacle names {duplicates}")
        reserved = sorted(set(names) & set(RESERVED_OBSTACLE_NAMES))
        if reserved:
            raise SceneError(f"Scene: obstacle names {reserved} are reserved")

    def _check_positions(self) -> None:
        """The scene's positions within `POSITION_RANGE` (not Pose2D's or Obstacle's own
        check: the planner's poses and a moving obstacle's snapshots may go beyond)."""
        poses = {"start": self.start, "goal": self.goal}
        poses.update((f"footsteps[{i}].pose", f.pose) for i, f in enumerate(self.footsteps))
        poses.update((f"commands[{i}].goal", c.goal) for i, c in enumerate(self.commands))
        for owner, pose in poses.items():
            if pose is not None:
                check_number(f"Scene.{owner}", "x", pose.x, POSITION_RANGE)
                check_number(f"Scene.{owner}", "y", pose.y, POSITION_RANGE)
        for obstacle in self.obstacles:
            check_vector(
                f"Scene: obstacle {obstacle.name!r}", "pos", obstacle.pos, 3, POSITION_RANGE
            )

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name``."""
        for obstacle in self.obstacles:
            if obstacle.name == name:
                return obstacle
        available = [o.name for o in self.obstacles]
        raise SceneError(
            f"obstacle {name!r} does not exist in scene {self.name!r}. "
            f"Available obstacle names: {available}"
        )
