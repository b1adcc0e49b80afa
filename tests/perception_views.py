"""Synthetic views for the perception tests: head-camera poses around an object and the
clouds they give (rendered analytically by `perception.raycast`, optionally with the noise
model and the smoothing the pipeline applies)."""

from __future__ import annotations

import numpy as np

from perception.cloud_filters import voxel_downsample
from perception.clustering import euclidean_clusters, split_clusters
from perception.depth_cloud import XTION, depth_to_world_points, noisy_depth
from perception.depth_smoothing import smooth_depth
from perception.floor_ransac import remove_planes
from perception.raycast import look_at, render_depth
from scenes.model import Obstacle

#: Lola's head camera height above the floor [m] (about; `sim/assets/lola.xml`).
HEAD_HEIGHT_M = 1.65
#: Horizontal distance of the test views from the object [m] (the camera sees from 0.8 m).
VIEW_DISTANCE_M = 1.4

BOX = Obstacle(name="box", shape="box", pos=(2.0, 0.0, 0.2), yaw=0.3, size=(0.4, 0.5, 0.4))
CYLINDER = Obstacle(name="post", shape="cylinder", pos=(2.0, 0.0, 0.4), radius=0.1, length=0.8)
BAR = Obstacle(name="bar", shape="box", pos=(2.0, 0.0, 0.05), yaw=0.6, size=(0.05, 1.0, 0.1))
SPHERE = Obstacle(name="ball", shape="sphere", pos=(2.0, 0.0, 0.2), radius=0.2)
SHAPES = {"box": BOX, "cylinder": CYLINDER, "bar": BAR, "sphere": SPHERE}


def view_around(target: Obstacle, azimuth_rad: float, distance_m: float = VIEW_DISTANCE_M):
    """A head camera ``distance_m`` from the target horizontally, at ``azimuth_rad`` about it
    (pi: on the -x side, looking along +x), looking at its lower part. # (4, 4)"""
    centre = np.array(target.pos)
    eye = centre[:2] + distance_m * np.array([np.cos(azimuth_rad), np.sin(azimuth_rad)])
    return look_at([eye[0], eye[1], HEAD_HEIGHT_M], [centre[0], centre[1], 0.2])


def sides(target: Obstacle, n_views: int) -> list[np.ndarray]:
    """``n_views`` cameras 120 degrees apart around the target, the first from the front."""
    return [view_around(target, np.pi + 0.2 + k * 2.0 * np.pi / 3.0) for k in range(n_views)]


def view_depth(obstacles, pose, rng: np.random.Generator | None) -> np.ndarray:
    """The depth image of a view; with ``rng``, with the noise model, then smoothed."""
    depth = render_depth(XTION, pose, obstacles)
    if rng is None:
        return depth
    return smooth_depth(noisy_depth(depth, XTION, rng), XTION)


def object_cluster(obstacles, poses, rng: np.random.Generator | None, seed: int = 0):
    """The largest cluster off the floor in the union of the views' voxel-filtered clouds,
    and the floor's height under the first obstacle. # (n, 3), float"""
    clouds = [depth_to_world_points(view_depth(obstacles, p, rng), XTION, p) for p in poses]
    points = voxel_downsample(np.vstack(clouds))
    left, floor, _ = remove_planes(points, np.random.default_rng(seed))
    clusters = split_clusters(left, euclidean_clusters(left))
    return clusters[0], float(floor.height_m(*obstacles[0].pos[:2]))
