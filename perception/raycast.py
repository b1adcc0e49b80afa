"""Analytic depth images of obstacles on a floor, by casting one ray per pixel in numpy.

For the tests and the benchmark: a true depth image of known shapes, to which
:func:`perception.depth_cloud.noisy_depth` adds the sensor's errors. It is not the
simulator's camera (issue 17 renders with MuJoCo); it uses the same frames as
:mod:`perception.depth_cloud` (MuJoCo's camera frame, planar depth), so a point it renders
comes back onto the shape's surface through :func:`perception.depth_cloud.depth_to_world_points`.

Shapes: boxes (yawed), cylinders and capsules (any axis) and spheres; the floor is the plane
z = ``floor_z_m``. Rays are vectorised over the pixels, with one pass per obstacle.
"""

from __future__ import annotations

import numpy as np

from perception.depth_cloud import CameraIntrinsics, pose_matrix
from perception.exceptions import PerceptionError
from scenes.model import Obstacle

RENDERED_SHAPES = ("box", "cylinder", "capsule", "sphere")


def _rotation_z(yaw_rad: float) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _positive_min(*candidates: np.ndarray) -> np.ndarray:
    """The smallest positive finite entry per ray, inf where there is none."""
    stack = np.stack(candidates)
    stack = np.where(np.isfinite(stack) & (stack > 1e-9), stack, np.inf)
    return stack.min(axis=0)


def _box_hits(origin: np.ndarray, rays: np.ndarray, box: Obstacle) -> np.ndarray:
    rot = _rotation_z(box.yaw)
    o = rot.T @ (origin - np.array(box.pos))
    d = rays @ rot  # each row R^T d
    half = 0.5 * np.array(box.size)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    t_near = np.nanmax(np.minimum(t1, t2), axis=1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (t_near <= t_far) & (t_near > 0.0)
    return np.where(hit, t_near, np.inf)


def _sphere_hits(origin: np.ndarray, rays: np.ndarray, centre: np.ndarray, r: float):
    w = origin - centre
    a = np.einsum("ij,ij->i", rays, rays)
    b = 2.0 * rays @ w
    c = w @ w - r * r
    disc = b * b - 4.0 * a * c
    root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    return _positive_min((-b - root) / (2.0 * a), (-b + root) / (2.0 * a))


def _round_hits(origin: np.ndarray, rays: np.ndarray, body: Obstacle) -> np.ndarray:
    """A cylinder's side and end discs, or a capsule's side and end spheres."""
    axis = body.axis_world()
    centre = np.array(body.pos)
    half, r = 0.5 * body.length, body.radius
    w = origin - centre
    d_axial = rays @ axis
    w_axial = w @ axis
    d_perp = rays - np.outer(d_axial, axis)
    w_perp = w - w_axial * axis
    a = np.einsum("ij,ij->i", d_perp, d_perp)
    b = 2.0 * d_perp @ w_perp
    c = w_perp @ w_perp - r * r
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        side = [(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)]
        side = [np.where(np.abs(w_axial + s * d_axial) <= half, s, np.inf) for s in side]
        if body.shape == "capsule":
            ends = [_sphere_hits(origin, rays, centre + sign * half * axis, r) for sign in (-1, 1)]
        else:
            ends = []
            for sign in (-1.0, 1.0):
                s = (sign * half - w_axial) / d_axial
                radial = w_perp + s[:, None] * d_perp
                inside = np.einsum("ij,ij->i", radial, radial) <= r * r
                ends.append(np.where(inside, s, np.inf))
    return _positive_min(*side, *ends)


def render_depth(
    intrinsics: CameraIntrinsics,
    world_from_camera,
    obstacles: tuple[Obstacle, ...] | list[Obstacle],
    floor_z_m: float | None = 0.0,
) -> np.ndarray:
    """The true planar depth of each pixel in [m], inf where the ray hits nothing (range
    limits are not applied: :func:`perception.depth_cloud.depth_to_camera_points` and
    :func:`perception.depth_cloud.noisy_depth` apply them). # (H, W)

    ``floor_z_m`` None leaves the floor out.
    """
    pose = pose_matrix(world_from_camera)
    rays = intrinsics.ray_directions().reshape(-1, 3) @ pose[:3, :3].T  # planar depth 1
    origin = pose[:3, 3]
    depth = np.full(len(rays), np.inf)
    if floor_z_m is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = _positive_min(depth, (floor_z_m - origin[2]) / rays[:, 2])
    for obstacle in obstacles:
        if obstacle.shape == "box":
            hits = _box_hits(origin, rays, obstacle)
        elif obstacle.shape == "sphere":
            hits = _sphere_hits(origin, rays, np.array(obstacle.pos), obstacle.radius)
        elif obstacle.shape in ("cylinder", "capsule"):
            hits = _round_hits(origin, rays, obstacle)
        else:
            raise PerceptionError(
                f"obstacle {obstacle.name!r}: cannot render a {obstacle.shape}; rendered "
                f"shapes: {RENDERED_SHAPES}"
            )
        depth = np.minimum(depth, hits)
    return depth.reshape(intrinsics.height_px, intrinsics.width_px)


def look_at(eye_m, target_m) -> np.ndarray:
    """The world-from-camera pose of a camera at ``eye_m`` looking at ``target_m`` with the
    image's up as close to world +z as it can be (MuJoCo's frame: it looks along -z). # (4, 4)"""
    eye = np.asarray(eye_m, dtype=float)
    forward = np.asarray(target_m, dtype=float) - eye
    norm = np.linalg.norm(forward)
    if norm == 0.0:
        raise PerceptionError("look_at: the eye and the target are the same point")
    forward /= norm
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:
        raise PerceptionError("look_at: looking straight up or down leaves 'up' undefined")
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([right, up, -forward])
    pose[:3, 3] = eye
    return pose
