"""Scene files: load and validate the TOML description of an obstacle course.

A scene file is a contract that other tools write, so every key is checked and every error
is a :class:`SceneError` naming the file, the key path and the valid alternatives::

    name = "paper_simulation"      # optional; default: the file's stem
    description = "one line"        # optional
    seed = 0                        # optional int >= 0 (a command line --seed overrides it)
    [start]
    pose = [0.0, 0.0, 0.0]          # x [m], y [m], yaw [rad] of the point between the feet
    [goal]
    pose = [4.0, 0.0, 0.0]          # x [m], y [m], yaw [rad]
    velocity = 0.3                  # desired mean speed [m/s], in (0, 2]
    [walking]                       # optional
    step_time = [0.7, 1.2]          # T_step,min, T_step,max [s]; 0 < min <= max <= 5
    [[obstacles]]
    name = "bar"                    # optional; default "obstacle_<index>"
    shape = "box"                   # box | cylinder | sphere | capsule | mesh
    size = [0.1, 1.0, 0.12]         # box: full extents x, y, z [m]
    pos = [1.6, 0.0, 0.06]          # centre [m]
    yaw = 0.0                       # [rad], optional
    velocity = [0.0, 0.0]           # optional [vx, vy] [m/s], |v| <= 2; moves from t = 0
    [[footsteps]]                   # optional explicit footsteps
    foot = "left"                   # left | right
    pose = [0.3, 0.1, 0.0]          # x [m], y [m], yaw [rad]
    clearance = 0.05                # optional swing clearance [m], in [0, 0.5]
    [[pushes]]                      # optional external pushes
    time = 2.0                      # start [s], >= 0
    force = [50.0, 0.0, 0.0]        # [N], each component within +-2000
    duration = 0.1                  # [s], in (0, 5]
    [model_error]                   # optional
    upper_body_mass_scale = 1.0     # in [0.5, 2.0]
    [[commands]]                    # optional changes of the goal or speed during the walk
    time = 5.0                      # sim time [s], >= 0; applied before the next step's plan
    goal = [4.0, 1.0, 0.5]          # optional new goal x [m], y [m], yaw [rad]
    velocity = 0.2                  # optional new desired mean speed [m/s], in (0, 2]

Cylinders and capsules take ``radius`` and ``length`` [m] and an optional ``axis``; spheres
take ``radius``; meshes take ``file`` (relative to the scene file, inside its folder) and an
optional ``scale``. See :class:`Obstacle` for the frames.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pathlib
import tomllib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, NoReturn

import numpy as np
import trimesh

from scenes import footprint
from scenes.exceptions import SceneError

SHAPES = ("box", "cylinder", "sphere", "capsule", "mesh")
FEET = ("left", "right")
RESERVED_OBSTACLE_NAMES = ("floor",)

DEFAULT_STEP_TIME_S = (0.7, 1.2)
MAX_VELOCITY_MPS = 2.0
MAX_STEP_TIME_S = 5.0
MAX_OBSTACLE_SIZE_M = 100.0
MAX_CLEARANCE_M = 0.5
MAX_PUSH_FORCE_N = 2000.0
MAX_PUSH_DURATION_S = 5.0
MAX_OBSTACLE_SPEED_MPS = 2.0
UPPER_BODY_MASS_SCALE_RANGE = (0.5, 2.0)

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
EXPECTATIONS = ("reached", "unreachable")
WALKING_KEYS = ("step_time",)
OBSTACLE_COMMON_KEYS = ("name", "shape", "pos", "yaw")
OBSTACLE_MOTION_KEYS = ("velocity",)  # any shape; listed after the shape's own keys
SHAPE_KEYS = {
    "box": ("size",),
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
FOOTSTEP_KEYS = ("foot", "pose", "clearance")
PUSH_KEYS = ("time", "force", "duration")
MODEL_ERROR_KEYS = ("upper_body_mass_scale",)
COMMAND_KEYS = ("time", "goal", "velocity")

# Optional Obstacle fields that each shape needs (all others must stay None).
_SHAPE_FIELDS = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("mesh_file",),
}
_VERTICAL = (0.0, 0.0, 1.0)
_CIRCLE_SEGMENTS = 64  # polygon sides used to bound a tilted cylinder's end discs


# --------------------------------------------------------------------------------------
# Ranges shared by the parser (which knows key paths) and __post_init__ (which does not).


@dataclass(frozen=True)
class _Range:
    """Closed or half-open interval of valid values; ``unit`` is only for messages."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def problem(self, value: float) -> str | None:
        if not math.isfinite(value):
            return f"must be finite, got {value!r}"
        too_low = value <= self.lo if self.lo_open else value < self.lo
        too_high = value >= self.hi if self.hi_open else value > self.hi
        if too_low or too_high:
            return f"must be {self.text()}, got {value!r}"
        return None

    def text(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        parts = []
        if self.lo > -math.inf:
            parts.append(f"{'>' if self.lo_open else '>='} {self.lo:g}{unit}")
        if self.hi < math.inf:
            parts.append(f"{'<' if self.hi_open else '<='} {self.hi:g}{unit}")
        return " and ".join(parts) if parts else "finite"


_ANY = _Range()
_SIZE = _Range(0.0, MAX_OBSTACLE_SIZE_M, lo_open=True, unit="m")
_SCALE = _Range(0.0, lo_open=True)
_VELOCITY = _Range(0.0, MAX_VELOCITY_MPS, lo_open=True, unit="m/s")
_STEP_TIME = _Range(0.0, MAX_STEP_TIME_S, lo_open=True, unit="s")
_CLEARANCE = _Range(0.0, MAX_CLEARANCE_M, unit="m")
_PUSH_TIME = _Range(0.0, unit="s")
_COMMAND_TIME = _Range(0.0, unit="s")
_PUSH_FORCE = _Range(-MAX_PUSH_FORCE_N, MAX_PUSH_FORCE_N, unit="N")
_PUSH_DURATION = _Range(0.0, MAX_PUSH_DURATION_S, lo_open=True, unit="s")
_MASS_SCALE = _Range(*UPPER_BODY_MASS_SCALE_RANGE)


def _check(owner: str, name: str, value: float, rng: _Range) -> float:
    """Validate one field in ``__post_init__``; returns it as float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SceneError(f"{owner}.{name} must be a number, got {value!r}")
    problem = rng.problem(float(value))
    if problem:
        raise SceneError(f"{owner}.{name} {problem}")
    return float(value)


def _check_vector(owner: str, name: str, value: Any, n: int, rng: _Range) -> tuple:
    values = tuple(value)
    if len(values) != n:
        raise SceneError(f"{owner}.{name} must have {n} components, got {values!r}")
    return tuple(_check(owner, f"{name}[{i}]", v, rng) for i, v in enumerate(values))


# --------------------------------------------------------------------------------------
# Result types.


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
            object.__setattr__(self, name, _check("Pose2D", name, getattr(self, name), _ANY))


@functools.lru_cache(maxsize=64)
def _load_mesh_cached(
    path: pathlib.Path, mtime_ns: int, size: int
) -> tuple[np.ndarray, np.ndarray]:
    # mtime_ns and size are part of the cache key so an edited file is read again.
    del mtime_ns, size
    mesh = trimesh.load(path, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh):
        raise ValueError(f"trimesh returned a {type(mesh).__name__}, not a Trimesh")
    if len(mesh.faces) == 0:
        raise ValueError(f"the mesh has no faces ({len(mesh.vertices)} vertices)")
    vertices = np.array(mesh.vertices, dtype=float)  # (n, 3)
    faces = np.array(mesh.faces, dtype=np.int64)  # (m, 3)
    if not np.all(np.isfinite(vertices)):
        raise ValueError("vertices are not all finite")
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


def load_mesh(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3)`` in the file's units and faces ``(m, 3)`` of a mesh file, cached.

    Raises:
        ValueError, OSError: Whatever trimesh raises, or ValueError when the file holds no
            mesh with faces. The arrays are read-only because they are shared.
    """
    stat = path.stat()
    return _load_mesh_cached(path, stat.st_mtime_ns, stat.st_size)


@dataclass(frozen=True)
class Obstacle:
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

    def __post_init__(self) -> None:
        owner = f"Obstacle {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise SceneError(f"{owner}: name must be a non-empty string")
        if self.shape not in SHAPES:
            raise SceneError(f"{owner}: unknown shape {self.shape!r}; valid shapes: {SHAPES}")
        set_ = object.__setattr__
        set_(self, "pos", _check_vector(owner, "pos", self.pos, 3, _ANY))
        set_(self, "yaw", _check(owner, "yaw", self.yaw, _ANY))
        uses = _SHAPE_FIELDS[self.shape]
        for name in ("size", "radius", "length", "mesh_file"):
            given = getattr(self, name) is not None
            if given != (name in uses):
                need = "needs" if name in uses else "does not take"
                raise SceneError(f"{owner}: a {self.shape} {need} {name}")
        if self.size is not None:
            set_(self, "size", _check_vector(owner, "size", self.size, 3, _SIZE))
        if self.radius is not None:
            set_(self, "radius", _check(owner, "radius", self.radius, _SIZE))
        if self.length is not None:
            set_(self, "length", _check(owner, "length", self.length, _SIZE))
        axis = np.array(_check_vector(owner, "axis", self.axis, 3, _ANY))
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise SceneError(f"{owner}: axis must be non-zero")
        if self.shape not in ("cylinder", "capsule") and tuple(axis) != _VERTICAL:
            raise SceneError(f"{owner}: a {self.shape} does not take axis")
        set_(self, "axis", tuple(float(a) for a in axis / norm))
        set_(self, "scale", _check_vector(owner, "scale", self.scale, 3, _SCALE))
        if self.shape != "mesh" and self.scale != (1.0, 1.0, 1.0):
            raise SceneError(f"{owner}: a {self.shape} does not take scale")
        if self.mesh_file is not None:
            mesh_file = pathlib.Path(self.mesh_file)
            if not mesh_file.is_absolute():
                raise SceneError(f"{owner}: mesh_file must be absolute, got {mesh_file}")
            set_(self, "mesh_file", mesh_file)
        velocity = _check_vector(owner, "velocity", self.velocity, 2, _ANY)
        speed = math.hypot(*velocity)
        if speed > MAX_OBSTACLE_SPEED_MPS:
            raise SceneError(
                f"{owner}: velocity {list(velocity)} has a speed of {speed:g} m/s; "
                f"|v| must be <= {MAX_OBSTACLE_SPEED_MPS:g} m/s"
            )
        set_(self, "velocity", velocity)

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

    def axis_world(self) -> np.ndarray:
        """Unit symmetry axis in world coordinates, ``Rz(yaw) @ axis``. # (3,)"""
        return footprint.rotation_z(self.yaw) @ np.array(self.axis)

    def vertices_world(self) -> np.ndarray:
        """Mesh vertices scaled, yawed and translated into the world, in [m]. # (n, 3)"""
        if self.shape != "mesh" or self.mesh_file is None:
            raise SceneError(f"obstacle {self.name!r} is a {self.shape}, not a mesh")
        vertices, _ = load_mesh(self.mesh_file)
        rot = footprint.rotation_z(self.yaw)
        return (vertices * np.array(self.scale)) @ rot.T + np.array(self.pos)

    def faces(self) -> np.ndarray:
        """Mesh faces as vertex indices into :meth:`vertices_world`. # (m, 3), read-only"""
        if self.shape != "mesh" or self.mesh_file is None:
            raise SceneError(f"obstacle {self.name!r} is a {self.shape}, not a mesh")
        return load_mesh(self.mesh_file)[1]

    def z_extent(self) -> tuple[float, float]:
        """Lowest and highest z of the obstacle's body in [m]."""
        z = self.pos[2]
        if self.shape == "box":
            half = 0.5 * self.size[2]
        elif self.shape == "sphere":
            half = self.radius
        elif self.shape in ("cylinder", "capsule"):
            az = abs(float(self.axis[2]))  # yaw does not change the z component
            half = 0.5 * self.length * az
            if self.shape == "capsule":
                half += self.radius
            else:
                half += self.radius * math.sqrt(max(0.0, 1.0 - az * az))
        else:
            vz = self.vertices_world()[:, 2]
            return float(vz.min()), float(vz.max())
        return z - half, z + half

    def footprint_overlaps(self, polygon_xy: np.ndarray) -> bool:
        """Whether the obstacle's vertical projection overlaps a convex polygon ``(k, 2)``.

        Exact for boxes, spheres, capsules and vertical cylinders. A tilted cylinder's
        projection is bounded by the hull of polygons circumscribing its end discs (at most
        0.12 % of the radius too large); a mesh is replaced by its convex hull.
        """
        pos_xy = np.array(self.pos[:2])
        if self.shape == "box":
            corners = footprint.rectangle_corners(pos_xy, self.yaw, *self.size[:2])
            return footprint.convex_polygons_overlap(corners, polygon_xy)
        if self.shape in ("sphere", "capsule"):
            half = 0.0 if self.shape == "sphere" else 0.5 * self.length
            a = self.axis_world()[:2] * half
            distance = footprint.segment_polygon_distance(pos_xy - a, pos_xy + a, polygon_xy)
            return distance < self.radius - footprint.TOLERANCE_M
        if self.shape == "cylinder":
            axis = self.axis_world()
            if np.hypot(axis[0], axis[1]) < 1e-12:  # vertical: a disc
                distance = footprint.segment_polygon_distance(pos_xy, pos_xy, polygon_xy)
                return distance < self.radius - footprint.TOLERANCE_M
            return footprint.convex_polygons_overlap(self._tilted_cylinder_hull(), polygon_xy)
        hull = footprint.convex_hull_2d(self.vertices_world()[:, :2])
        return footprint.convex_polygons_overlap(hull, polygon_xy)

    def intersects_vertical_prism(self, polygon_xy: np.ndarray, z_min: float, z_max: float) -> bool:
        """Whether the obstacle meets the prism ``polygon_xy x [z_min, z_max]`` (in [m]).

        Tested as footprint overlap plus z-extent overlap: exact for boxes and vertical
        cylinders, conservative (may report an overlap that is not there) for round or
        tilted bodies whose top or bottom lies outside ``[z_min, z_max]``, and for meshes.
        """
        low, high = self.z_extent()
        if high <= z_min + footprint.TOLERANCE_M or low >= z_max - footprint.TOLERANCE_M:
            return False
        return self.footprint_overlaps(polygon_xy)

    def _tilted_cylinder_hull(self) -> np.ndarray:
        axis = self.axis_world()
        u = np.cross(axis, [0.0, 0.0, 1.0])
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        theta = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_SEGMENTS, endpoint=False)
        # A regular polygon with this circumradius contains the circle of the given radius.
        r = self.radius / math.cos(math.pi / _CIRCLE_SEGMENTS)
        ring = r * (np.outer(np.cos(theta), u) + np.outer(np.sin(theta), v))  # (N, 3)
        center = np.array(self.pos)
        ends = [center + s * 0.5 * self.length * axis for s in (-1.0, 1.0)]
        points = np.vstack([end + ring for end in ends])[:, :2]
        return footprint.convex_hull_2d(points)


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
            clearance = _check("Footstep", "clearance_m", self.clearance_m, _CLEARANCE)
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
        set_(self, "time_s", _check("Push", "time_s", self.time_s, _PUSH_TIME))
        set_(self, "force_n", _check_vector("Push", "force_n", self.force_n, 3, _PUSH_FORCE))
        set_(self, "duration_s", _check("Push", "duration_s", self.duration_s, _PUSH_DURATION))


@dataclass(frozen=True)
class ModelError:
    """Deliberate differences between the controller's model and the simulated robot.

    Attributes:
        upper_body_mass_scale: Simulated upper-body mass over modelled mass (unitless).
    """

    upper_body_mass_scale: float = 1.0

    def __post_init__(self) -> None:
        scale = _check(
            "ModelError", "upper_body_mass_scale", self.upper_body_mass_scale, _MASS_SCALE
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
        set_(self, "time_s", _check("Command", "time_s", self.time_s, _COMMAND_TIME))
        if self.goal is None and self.velocity_mps is None:
            raise SceneError("Command needs a goal, a velocity_mps or both")
        if self.goal is not None and not isinstance(self.goal, Pose2D):
            raise SceneError(f"Command.goal must be a Pose2D or None, got {self.goal!r}")
        if self.velocity_mps is not None:
            set_(
                self,
                "velocity_mps",
                _check("Command", "velocity_mps", self.velocity_mps, _VELOCITY),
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
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SceneError(f"Scene.seed must be an integer >= 0, got {self.seed!r}")
        set_(self, "velocity_mps", _check("Scene", "velocity_mps", self.velocity_mps, _VELOCITY))
        t_min = _check("Scene", "step_time_min_s", self.step_time_min_s, _STEP_TIME)
        t_max = _check("Scene", "step_time_max_s", self.step_time_max_s, _STEP_TIME)
        if t_min > t_max:
            raise SceneError(f"Scene.step_time_min_s {t_min} s is above step_time_max_s {t_max} s")
        set_(self, "step_time_min_s", t_min)
        set_(self, "step_time_max_s", t_max)
        for name in ("obstacles", "footsteps", "pushes", "commands"):
            set_(self, name, tuple(getattr(self, name)))
        for command in self.commands:
            if not isinstance(command, Command):
                raise SceneError(f"Scene.commands must hold Command objects, got {command!r}")
        names = [o.name for o in self.obstacles]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise SceneError(f"Scene: duplicate obstacle names {duplicates}")
        reserved = sorted(set(names) & set(RESERVED_OBSTACLE_NAMES))
        if reserved:
            raise SceneError(f"Scene: obstacle names {reserved} are reserved")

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


# --------------------------------------------------------------------------------------
# Parsing with key paths.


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


class _Parser:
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
                self.fail(
                    f"{key}.{k}" if key else str(k),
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

    def number(self, value: Any, key: str, rng: _Range = _ANY) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be a number, got {_type_name(value)} {_short(value)}")
        problem = rng.problem(float(value))
        if problem:
            self.fail(key, problem)
        return float(value)

    def vector(self, value: Any, key: str, n: int, form: str, rng: _Range = _ANY) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            self.fail(key, f"must be {form} ({n} numbers), got {_short(value)}")
        return tuple(self.number(v, f"{key}[{i}]", rng) for i, v in enumerate(value))

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            self.fail(key, f"must be a string, got {_type_name(value)} {_short(value)}")
        return value

    def pose(self, value: Any, key: str) -> Pose2D:
        x, y, yaw = self.vector(value, key, 3, "[x, y, yaw] in [m, m, rad]")
        return Pose2D(x, y, yaw)

    # Scene parts.

    def scene(self, data: Any, default_name: str, path: pathlib.Path | None) -> Scene:
        data = self.table(data, "", TOP_LEVEL_KEYS, "at the top level")

        name = default_name
        if "name" in data:
            name = self.string(data["name"], "name")
            if not name.strip():
                self.fail("name", "must not be empty")
        description = self.string(data.get("description", ""), "description")
        if "\n" in description or "\r" in description:
            self.fail("description", "must be one line")
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            self.fail("seed", f"must be an integer, got {_type_name(seed)} {_short(seed)}")
        if seed < 0:
            self.fail("seed", f"must be >= 0, got {seed}")

        for table_name in ("start", "goal"):
            if table_name not in data:
                self.fail(table_name, f"missing required table [{table_name}]")
        start_table = self.table(data["start"], "start", START_KEYS, "in [start]")
        start = self.pose(self.required(start_table, "start", "pose"), "start.pose")
        goal_table = self.table(data["goal"], "goal", GOAL_KEYS, "in [goal]")
        goal = self.pose(self.required(goal_table, "goal", "pose"), "goal.pose")
        velocity = self.number(
            self.required(goal_table, "goal", "velocity"), "goal.velocity", _VELOCITY
        )
        expect = "reached"
        if "expect" in goal_table:
            expect = self.string(goal_table["expect"], "goal.expect")
            if expect not in EXPECTATIONS:
                self.fail(
                    "goal.expect", f"unknown expectation {expect!r}; valid: {list(EXPECTATIONS)}"
                )

        walking = self.table(data.get("walking", {}), "walking", WALKING_KEYS, "in [walking]")
        t_min, t_max = DEFAULT_STEP_TIME_S
        if "step_time" in walking:
            t_min, t_max = self.vector(
                walking["step_time"],
                "walking.step_time",
                2,
                "[T_step,min, T_step,max] in [s]",
                _STEP_TIME,
            )
            if t_min > t_max:
                self.fail(
                    "walking.step_time",
                    f"T_step,min {t_min:g} s is above T_step,max {t_max:g} s; "
                    "write [min, max] with min <= max",
                )

        obstacles = self.obstacles(data.get("obstacles", []), start)
        footsteps = tuple(
            self.footstep(item, f"footsteps[{i}]")
            for i, item in enumerate(self.array_of_tables(data.get("footsteps", []), "footsteps"))
        )
        pushes = tuple(
            self.push(item, f"pushes[{i}]")
            for i, item in enumerate(self.array_of_tables(data.get("pushes", []), "pushes"))
        )
        model_error_table = self.table(
            data.get("model_error", {}), "model_error", MODEL_ERROR_KEYS, "in [model_error]"
        )
        model_error = ModelError(
            self.number(
                model_error_table.get("upper_body_mass_scale", 1.0),
                "model_error.upper_body_mass_scale",
                _MASS_SCALE,
            )
        )
        commands = tuple(
            self.command(item, f"commands[{i}]")
            for i, item in enumerate(self.array_of_tables(data.get("commands", []), "commands"))
        )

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

    def obstacles(self, value: Any, start: Pose2D) -> tuple[Obstacle, ...]:
        items = self.array_of_tables(value, "obstacles")
        obstacles: list[Obstacle] = []
        first_index: dict[str, int] = {}
        stance = footprint.stance_rectangle(start.x, start.y, start.yaw)
        for i, item in enumerate(items):
            key = f"obstacles[{i}]"
            obstacle = self.obstacle(item, key, default_name=f"obstacle_{i}")
            if obstacle.name in RESERVED_OBSTACLE_NAMES:
                self.fail(
                    f"{key}.name",
                    f"obstacle name {obstacle.name!r} is reserved "
                    f"(reserved names: {', '.join(RESERVED_OBSTACLE_NAMES)})",
                )
            if obstacle.name in first_index:
                self.fail(
                    f"{key}.name",
                    f"duplicate obstacle name {obstacle.name!r}, "
                    f"also used by obstacles[{first_index[obstacle.name]}]",
                )
            first_index[obstacle.name] = i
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
        shapes = ", ".join(SHAPES)
        if "shape" not in value:
            self.fail(f"{key}.shape", f"missing required key; one of: {shapes}")
        shape = self.string(value["shape"], f"{key}.shape")
        if shape not in SHAPES:
            self.fail(f"{key}.shape", f"unknown shape {shape!r}; valid shapes: {shapes}")
        allowed = OBSTACLE_COMMON_KEYS + SHAPE_KEYS[shape] + OBSTACLE_MOTION_KEYS
        table = self.table(value, key, allowed, f"for a {shape}")
        for name in SHAPE_REQUIRED_KEYS[shape] + ("pos",):
            self.required(table, key, name)

        name = default_name
        if "name" in table:
            name = self.string(table["name"], f"{key}.name")
            if not name.strip():
                self.fail(f"{key}.name", "must not be empty")
        fields: dict[str, Any] = {
            "name": name,
            "shape": shape,
            "pos": self.vector(table["pos"], f"{key}.pos", 3, "[x, y, z] in [m]"),
            "yaw": self.number(table.get("yaw", 0.0), f"{key}.yaw"),
        }
        if "velocity" in table:
            fields["velocity"] = self.obstacle_velocity(table["velocity"], f"{key}.velocity")
        if shape == "box":
            fields["size"] = self.vector(
                table["size"], f"{key}.size", 3, "full extents [x, y, z] in [m]", _SIZE
            )
        if shape in ("cylinder", "capsule", "sphere"):
            fields["radius"] = self.number(table["radius"], f"{key}.radius", _SIZE)
        if shape in ("cylinder", "capsule"):
            fields["length"] = self.number(table["length"], f"{key}.length", _SIZE)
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
            return self.vector(value, key, 3, "a number or [sx, sy, sz]", _SCALE)
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(
                key,
                f"must be a number or [sx, sy, sz], got {_type_name(value)} {_short(value)}",
            )
        s = self.number(value, key, _SCALE)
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
            clearance = self.number(table["clearance"], f"{key}.clearance", _CLEARANCE)
        with self.at(key):
            return Footstep(foot=foot, pose=pose, clearance_m=clearance)

    def push(self, value: Any, key: str) -> Push:
        table = self.table(value, key, PUSH_KEYS, "in [[pushes]]")
        time_s = self.number(self.required(table, key, "time"), f"{key}.time", _PUSH_TIME)
        force = self.vector(
            self.required(table, key, "force"),
            f"{key}.force",
            3,
            "[fx, fy, fz] in [N]",
            _PUSH_FORCE,
        )
        duration = self.number(
            self.required(table, key, "duration"), f"{key}.duration", _PUSH_DURATION
        )
        with self.at(key):
            return Push(time_s=time_s, force_n=force, duration_s=duration)

    def command(self, value: Any, key: str) -> Command:
        table = self.table(value, key, COMMAND_KEYS, "in [[commands]]")
        time_s = self.number(self.required(table, key, "time"), f"{key}.time", _COMMAND_TIME)
        if "goal" not in table and "velocity" not in table:
            self.fail(
                key,
                "a command needs goal = [x, y, yaw] (in [m, m, rad]), velocity (desired mean "
                f"speed {_VELOCITY.text()}) or both",
            )
        goal = None
        if "goal" in table:
            goal = self.pose(table["goal"], f"{key}.goal")
        velocity = None
        if "velocity" in table:
            velocity = self.number(table["velocity"], f"{key}.velocity", _VELOCITY)
        with self.at(key):
            return Command(time_s=time_s, goal=goal, velocity_mps=velocity)


# --------------------------------------------------------------------------------------
# Public entry points.


def parse_scene(data: dict, *, source: str, folder: pathlib.Path) -> Scene:
    """Validate a scene given as a dict (as ``tomllib`` returns it).

    Args:
        data: The scene's keys, see the module docstring.
        source: Where the dict came from, used in error messages; its stem is the default
            scene name.
        folder: Folder that mesh file names are relative to and must stay inside.

    Returns:
        The scene, with ``path`` None.

    Raises:
        SceneError: The dict is not a valid scene.
    """
    return _Parser(source, pathlib.Path(folder)).scene(
        data, default_name=pathlib.PurePath(source).stem or source, path=None
    )


def load_scene(path: str | pathlib.Path) -> Scene:
    """Read and validate a scene file.

    Args:
        path: The TOML file.

    Returns:
        The scene, with ``path`` the file's absolute, resolved path.

    Raises:
        SceneError: The file does not exist, is not UTF-8 TOML, or is not a valid scene.
    """
    path = pathlib.Path(path)
    source = str(path)
    if not path.exists():
        raise SceneError("scene file does not exist", source)
    if not path.is_file():
        raise SceneError("not a file", source)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise SceneError(f"cannot read the file: {err}", source) from err
    if not raw.strip():
        raise SceneError("scene file is empty; it needs at least [start] and [goal]", source)
    if b"\x00" in raw:
        raise SceneError("not a text file (contains NUL bytes); expected UTF-8 TOML", source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise SceneError(f"not UTF-8 text: {err}", source) from err
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"TOML syntax error: {err}", source) from err
    resolved = path.resolve()
    parser = _Parser(source, resolved.parent)
    return parser.scene(data, default_name=path.stem, path=resolved)


def scenes_dir() -> pathlib.Path:
    """The folder of the ``scenes`` package, where the shipped ``.toml`` scenes live."""
    return pathlib.Path(__file__).resolve().parent


def list_scenes() -> list[pathlib.Path]:
    """The shipped scene files, sorted."""
    return sorted(scenes_dir().glob("*.toml"))


def resolve_scene(arg: str) -> pathlib.Path:
    """Turn a command line argument into a scene file path.

    Args:
        arg: A path to an existing file, or the name (file stem) of a shipped scene.

    Raises:
        SceneError: Neither; the message lists the shipped scene names.
    """
    path = pathlib.Path(arg)
    if path.is_file():
        return path
    for candidate in list_scenes():
        if candidate.stem == arg:
            return candidate
    available = [p.stem for p in list_scenes()]
    raise SceneError(
        f"{arg!r} is neither an existing file nor a scene name in {scenes_dir()}; "
        f"available scene names: {available}"
    )


__all__ = [
    "FEET",
    "SHAPES",
    "Command",
    "ModelError",
    "Footstep",
    "Obstacle",
    "Pose2D",
    "Push",
    "Scene",
    "list_scenes",
    "load_mesh",
    "load_scene",
    "parse_scene",
    "resolve_scene",
    "scenes_dir",
]
