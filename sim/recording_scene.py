"""The recording's static scene: the floor grid, the obstacles and the robot's geom shapes.

Each is logged once, static (`world/floor`, `world/obstacles/<name>`, `world/robot/<geom>`;
see `sim.recording` for the layout). The robot's shapes are drawn in each geom's own frame;
`sim.recording_ticks` gives them their poses over time.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from scenes import Scene
from scenes.orientation import obstacle_quat_wxyz
from sim.recording_style import (
    FLOOR_MARGIN_M,
    FLOOR_RADIUS_M,
    FLOOR_RGB,
    FLOOR_SPACING_M,
    OBSTACLE_RGB,
    ROBOT_LEFT_RGB,
    ROBOT_RGB,
    ROBOT_RIGHT_RGB,
    WALKABLE_RGB,
)

#: The MuJoCo geom types the recording draws for the robot, by the name used below.
ROBOT_SHAPES = {
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: "ellipsoid",
}


def rerun_quaternion(q_wxyz: np.ndarray) -> rr.Quaternion:
    """Rerun's quaternion (x, y, z, w order) of a MuJoCo one (w, x, y, z)."""
    w, x, y, z = (float(c) for c in q_wxyz)
    return rr.Quaternion(xyzw=[x, y, z, w])


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals of a triangle mesh. # (n, 3)"""
    tri = vertices[faces]  # (m, 3, 3)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # (m, 3), |.| = 2 area
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(norm > 0.0, norm, 1.0)


def grid_lines(x0: float, x1: float, y0: float, y1: float, spacing: float) -> list[np.ndarray]:
    """Lines (2, 3) at z = 0 every `spacing` [m] covering [x0, x1] x [y0, y1] [m]."""
    xs = np.arange(math.floor(x0 / spacing), math.ceil(x1 / spacing) + 1) * spacing
    ys = np.arange(math.floor(y0 / spacing), math.ceil(y1 / spacing) + 1) * spacing
    lines = [np.array([[x, ys[0], 0.0], [x, ys[-1], 0.0]]) for x in xs]
    lines += [np.array([[xs[0], y, 0.0], [xs[-1], y, 0.0]]) for y in ys]
    return lines


def check_robot_geoms(model: mujoco.MjModel, geom_ids: np.ndarray, names: list[str]) -> None:
    """Every robot collision geom is of a type in `ROBOT_SHAPES` (a property of lola.xml)."""
    for g, name in zip(geom_ids, names, strict=True):
        if int(model.geom_type[g]) not in ROBOT_SHAPES:
            kind = mujoco.mjtGeom(int(model.geom_type[g])).name
            raise ValueError(
                f"robot geom '{name}' is a {kind}; the recorder draws "
                f"{sorted(ROBOT_SHAPES.values())}"
            )


def log_static_scene(rec: rr.RecordingStream, scene: Scene) -> None:
    """The obstacles at their start pose and a floor grid around start, goal and obstacles."""
    for obstacle in scene.obstacles:
        rec.log(f"world/obstacles/{obstacle.name}", obstacle_archetype(obstacle), static=True)
    xs = [scene.start.x, scene.goal.x]
    ys = [scene.start.y, scene.goal.y]
    for obstacle in scene.obstacles:
        if obstacle.shape == "mesh":
            v = obstacle.vertices_world()
            xs += [float(v[:, 0].min()), float(v[:, 0].max())]
            ys += [float(v[:, 1].min()), float(v[:, 1].max())]
        else:
            xs.append(obstacle.pos[0])
            ys.append(obstacle.pos[1])
    lines = grid_lines(
        min(xs) - FLOOR_MARGIN_M,
        max(xs) + FLOOR_MARGIN_M,
        min(ys) - FLOOR_MARGIN_M,
        max(ys) + FLOOR_MARGIN_M,
        FLOOR_SPACING_M,
    )
    rec.log(
        "world/floor",
        rr.LineStrips3D(lines, colors=FLOOR_RGB, radii=FLOOR_RADIUS_M),
        static=True,
    )


def obstacle_archetype(obstacle: Any) -> rr.AsComponents:
    """The rerun archetype of a scene obstacle (`scenes.Obstacle`), world frame [m]."""
    rgb = WALKABLE_RGB if getattr(obstacle, "walkable", False) else OBSTACLE_RGB
    common = {"colors": rgb, "fill_mode": "solid", "labels": obstacle.name}
    if obstacle.shape == "box":
        return rr.Boxes3D(
            centers=[obstacle.pos],
            sizes=[obstacle.size],
            quaternions=[rerun_quaternion(obstacle_quat_wxyz(obstacle))],
            **common,
        )
    if obstacle.shape == "sphere":
        r = obstacle.radius
        return rr.Ellipsoids3D(centers=[obstacle.pos], half_sizes=[[r, r, r]], **common)
    if obstacle.shape == "cylinder":
        return rr.Cylinders3D(
            centers=[obstacle.pos],
            lengths=[obstacle.length],
            radii=[obstacle.radius],
            quaternions=[rerun_quaternion(obstacle_quat_wxyz(obstacle))],
            **common,
        )
    if obstacle.shape == "capsule":
        # rerun's capsule runs from its origin along +z; MuJoCo's is centred.
        start = np.asarray(obstacle.pos) - 0.5 * obstacle.length * obstacle.axis_world()
        return rr.Capsules3D(
            translations=[start],
            lengths=[obstacle.length],
            radii=[obstacle.radius],
            quaternions=[rerun_quaternion(obstacle_quat_wxyz(obstacle))],
            **common,
        )
    if obstacle.shape == "mesh":
        vertices = obstacle.vertices_world()
        faces = np.asarray(obstacle.faces())
        return rr.Mesh3D(
            vertex_positions=vertices,
            triangle_indices=faces,
            vertex_normals=vertex_normals(vertices, faces),
            albedo_factor=OBSTACLE_RGB,
        )
    raise ValueError(
        f"obstacle '{obstacle.name}' has shape {obstacle.shape!r}; the recorder draws "
        "box, sphere, cylinder, capsule, mesh"
    )


def log_robot_shapes(
    rec: rr.RecordingStream, model: mujoco.MjModel, geom_ids: np.ndarray, names: list[str]
) -> None:
    """Each robot collision geom's shape, static, in the geom's frame (`world/robot/<name>`);
    `left_*` geoms tinted blue, `right_*` green."""
    for g, name in zip(geom_ids, names, strict=True):
        size = model.geom_size[g]
        shape = ROBOT_SHAPES[int(model.geom_type[g])]
        color = ROBOT_RGB
        if name.startswith("left_"):
            color = ROBOT_LEFT_RGB
        elif name.startswith("right_"):
            color = ROBOT_RIGHT_RGB
        if shape == "capsule":
            archetype = rr.Capsules3D(
                translations=[[0.0, 0.0, -size[1]]],
                lengths=[2.0 * size[1]],
                radii=[size[0]],
                colors=color,
                fill_mode="solid",
            )
        elif shape == "sphere":
            archetype = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=color, fill_mode="solid")
        elif shape == "ellipsoid":
            archetype = rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode="solid")
        elif shape == "cylinder":
            archetype = rr.Cylinders3D(
                lengths=[2.0 * size[1]], radii=[size[0]], colors=color, fill_mode="solid"
            )
        else:  # box
            archetype = rr.Boxes3D(half_sizes=[size], colors=color, fill_mode="solid")
        rec.log(f"world/robot/{name}", archetype, static=True)
