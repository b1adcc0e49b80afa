"""Geometry of the collision model: Lola's collision geoms and the obstacles as coal shapes,
each with the bound the broadphase culls with (a box in the shape's frame swept by a
radius), added to a pinocchio `GeometryModel` (see `robot/collision_model.py`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import coal
import mujoco
import numpy as np
import pinocchio as pin
import trimesh

from robot.exceptions import RobotError
from scenes import Obstacle
from scenes.orientation import obstacle_quat_wxyz

_GEOM = mujoco.mjtGeom


@dataclass
class CullBounds:
    """Per geometry, the bounds of the broadphase, both boxes in the geometry's frame swept by
    a radius [m]: the first test's (centre, half sizes and radius; robot geoms: their bounding
    spheres) and the second's, tight (`box_halves`, `box_radii`, centred on the first's
    centre; robot geoms: a capsule's segment, a box's rounded core, a sphere's centre)."""

    centres_local: list = dataclasses.field(default_factory=list)
    halves: list = dataclasses.field(default_factory=list)
    radii: list = dataclasses.field(default_factory=list)
    box_halves: list = dataclasses.field(default_factory=list)
    box_radii: list = dataclasses.field(default_factory=list)

    def add(self, centre, half, radius: float, box_half=None, box_radius=None) -> None:
        """Add a geometry's bounds; the tight box defaults to the first."""
        self.centres_local.append(centre)
        self.halves.append(half)
        self.radii.append(radius)
        self.box_halves.append(half if box_half is None else box_half)
        self.box_radii.append(radius if box_radius is None else box_radius)


def tight_box(kind: int, size: np.ndarray, rounding: float = 0.0):
    """The tight bound of a MuJoCo primitive of type `kind` and `size`: (half sizes (3,) of
    a box in the geom's frame, the radius that sweeps it [m]) (a capsule: its segment along
    local z; a sphere: its centre; a box: its core less `rounding`); None for other types."""
    if kind == _GEOM.mjGEOM_CAPSULE:
        return np.array([0.0, 0.0, float(size[1])]), float(size[0])
    if kind == _GEOM.mjGEOM_SPHERE:
        return np.zeros(3), float(size[0])
    if kind == _GEOM.mjGEOM_BOX:
        return np.asarray(size, dtype=float) - rounding, float(rounding)
    return None


def robot_shape(mj: mujoco.MjModel, g: int, name: str, rounding: float):
    """coal shape of robot geom g, its bounding sphere's radius [m] and its tight bound
    (:func:`tight_box`)."""
    size = mj.geom_size[g]
    kind = mj.geom_type[g]
    if kind == _GEOM.mjGEOM_CAPSULE:
        r, h = float(size[0]), float(size[1])
        return (coal.Capsule(r, 2.0 * h), r + h, *tight_box(kind, size))
    if kind == _GEOM.mjGEOM_SPHERE:
        return (coal.Sphere(float(size[0])), float(size[0]), *tight_box(kind, size))
    if kind == _GEOM.mjGEOM_BOX:
        half = np.asarray(size, dtype=float)
        if rounding >= float(half.min()):
            raise RobotError(
                f"sole_rounding_m = {rounding} must be below the smallest half-size "
                f"{half.min()} of box geom '{name}'"
            )
        shape = coal.Box(*(2.0 * (half - rounding)))
        if rounding > 0.0:
            shape.setSweptSphereRadius(rounding)
        radius = float(np.linalg.norm(half - rounding)) + rounding
        return (shape, radius, *tight_box(kind, size, rounding))
    raise RobotError(
        f"robot collision geom '{name}' has type {_GEOM(kind).name}; supported: "
        "capsule, sphere, box"
    )


def add_robot_geometries(
    gm: pin.GeometryModel,
    pin_model: pin.Model,
    mj: mujoco.MjModel,
    geoms: list[int],
    rounding: float,
    bounds: CullBounds,
) -> dict[str, str]:
    """Add the MuJoCo collision geoms `geoms` to gm, as MuJoCo compiles lola.xml (same
    bodies, sizes and poses); returns geom name -> body name."""
    robot_body: dict[str, str] = {}
    for g in geoms:
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_GEOM, g)
        body = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, int(mj.geom_bodyid[g]))
        shape, radius, box_half, box_radius = robot_shape(mj, g, name, rounding)
        frame_id = pin_model.getFrameId(body, pin.BODY)
        if frame_id >= pin_model.nframes:
            raise RobotError(f"pinocchio model has no body frame '{body}' (geom '{name}')")
        frame = pin_model.frames[frame_id]
        placement = frame.placement * se3_from_wxyz(mj.geom_quat[g], mj.geom_pos[g])
        gm.addGeometryObject(
            pin.GeometryObject(name, frame.parentJoint, frame_id, placement, shape)
        )
        robot_body[name] = body
        bounds.add(np.zeros(3), np.zeros(3), radius, box_half, box_radius)
    return robot_body


#: The name of a walkable box's proxy for the feet: ``<obstacle name>`` + this. Obstacle
#: names never contain "/" (`scenes.model.NAME_SCOPE_SEPARATOR`), so no obstacle can take
#: a proxy's name.
FEET_PROXY_SUFFIX = "/feet"


def feet_proxy(obstacle: Obstacle, skin_m: float) -> Obstacle | None:
    """What the feet keep clear of a walkable box: the box with its top lowered by
    `skin_m` [m] (a sole resting on the top is `skin_m` from it), under the box's name (its
    geometry is named with `FEET_PROXY_SUFFIX`); None when nothing is left (a top lower
    than `skin_m`: the feet meet it as they meet the floor)."""
    height = obstacle.size[2] - skin_m
    if height <= 0.0:
        return None
    x, y, z = obstacle.pos
    return dataclasses.replace(
        obstacle,
        pos=(x, y, z - 0.5 * skin_m),
        size=(obstacle.size[0], obstacle.size[1], height),
        walkable=False,
    )


def _add_obstacle(gm: pin.GeometryModel, obstacle: Obstacle, bounds: CullBounds, name: str) -> None:
    shape, centre, half, radius = obstacle_shape(obstacle)
    R = obstacle_rotation(obstacle, obstacle.yaw)
    placement = pin.SE3(R, np.asarray(obstacle.pos, dtype=float))
    gm.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))
    bounds.add(centre, half, radius)


def add_obstacles(
    gm: pin.GeometryModel, obstacles, robot_names, bounds: CullBounds, skin_m: float = 0.0
) -> tuple[dict[str, Obstacle], dict[str, str | None]]:
    """Add the scene's obstacles to gm, world-fixed (parent joint 0), and after each
    walkable one its feet proxy (`feet_proxy`, top lowered by `skin_m` [m]); returns name
    -> obstacle, and walkable obstacle name -> its proxy's geometry name (None: none)."""
    out: dict[str, Obstacle] = {}
    proxies: dict[str, str | None] = {}
    for obstacle in obstacles:
        if obstacle.name in robot_names:
            raise RobotError(
                f"obstacle name '{obstacle.name}' is taken by a robot geom; robot geom "
                f"names: {sorted(robot_names)}"
            )
        _add_obstacle(gm, obstacle, bounds, obstacle.name)
        out[obstacle.name] = obstacle
        if obstacle.walkable:
            proxy = feet_proxy(obstacle, skin_m)
            name = obstacle.name + FEET_PROXY_SUFFIX
            proxies[obstacle.name] = None if proxy is None else name
            if proxy is not None:
                _add_obstacle(gm, proxy, bounds, name)
    return out, proxies


def se3_from_wxyz(quat_wxyz: np.ndarray, pos: np.ndarray) -> pin.SE3:
    """The pose of a unit quaternion (w, x, y, z) and a position [m]."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    R = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return pin.SE3(R, np.asarray(pos, dtype=float).copy())


def convex_hull_shape(vertices: np.ndarray) -> tuple[coal.Convex, np.ndarray, np.ndarray, float]:
    """Convex hull of points as a coal shape and its bounding box (centre, half sizes) [m]."""
    hull = trimesh.convex.convex_hull(np.asarray(vertices, dtype=float))
    verts = np.asarray(hull.vertices, dtype=float)  # (n, 3)
    faces = np.asarray(hull.faces, dtype=int)  # (m, 3)
    points = coal.StdVec_Vec3s()
    points.extend([v for v in verts])
    triangles = coal.StdVec_Triangle()
    triangles.extend([coal.Triangle(int(a), int(b), int(c)) for a, b, c in faces])
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    return coal.Convex(points, triangles), 0.5 * (lo + hi), 0.5 * (hi - lo), 0.0


def obstacle_shape(
    obstacle: Obstacle,
) -> tuple[coal.CollisionGeometry, np.ndarray, np.ndarray, float]:
    """coal shape of an obstacle in its own frame and its bound for the cull.

    The bound is a box (centre and half sizes in the obstacle's frame [m]) swept by a radius
    [m]: the shape lies inside it.
    """
    zero = np.zeros(3)
    if obstacle.shape == "box":
        size = np.asarray(obstacle.size, dtype=float)
        return coal.Box(*size), zero, 0.5 * size, 0.0
    if obstacle.shape == "sphere":
        return coal.Sphere(obstacle.radius), zero, zero, float(obstacle.radius)
    if obstacle.shape in ("cylinder", "capsule"):
        r, h = float(obstacle.radius), float(obstacle.length)
        if obstacle.shape == "cylinder":
            return coal.Cylinder(r, h), zero, np.array([r, r, 0.5 * h]), 0.0
        return coal.Capsule(r, h), zero, np.array([0.0, 0.0, 0.5 * h]), r
    # mesh: back into the obstacle's frame, pos + Rz(yaw) @ v_local = v_world
    R = obstacle_rotation(obstacle, obstacle.yaw)
    local = (obstacle.vertices_world() - np.asarray(obstacle.pos)) @ R
    return convex_hull_shape(local)


def obstacle_rotation(obstacle: Obstacle, yaw: float) -> np.ndarray:
    """R_world_obstacle (3, 3) for the obstacle turned to `yaw` [rad]: axis, then yaw."""
    if yaw != obstacle.yaw:
        obstacle = dataclasses.replace(obstacle, yaw=yaw)
    return se3_from_wxyz(obstacle_quat_wxyz(obstacle), np.zeros(3)).rotation
