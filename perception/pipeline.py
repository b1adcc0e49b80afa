"""One depth frame through the stages: smoothing, cloud, voxel grid, crop, floor, clusters.

The order and defaults of methods note 5 (1 cm voxels, a range cut, the floor by RANSAC
with a 4 cm threshold, Euclidean clusters); the volumes are fitted from the clusters by
:mod:`perception.volume_fit`, or kept over time by :mod:`perception.obstacle_map`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.cloud_filters import VOXEL_M, box_mask, voxel_downsample
from perception.clustering import (
    CLUSTER_TOLERANCE_M,
    MIN_CLUSTER_POINTS,
    euclidean_clusters,
    split_clusters,
)
from perception.depth_cloud import CameraIntrinsics, depth_to_world_points
from perception.depth_smoothing import smooth_depth
from perception.floor_ransac import FLOOR_THRESHOLD_M, Plane, remove_planes


@dataclass(frozen=True)
class FrameParams:
    """Parameters of one frame's processing.

    Attributes:
        smooth: Smooth the depth image first (:mod:`perception.depth_smoothing`).
        voxel_m: Voxel edge [m].
        crop_low_m: World-frame lower corner of the region kept (x, y, z) [m]; -inf opens
            an axis. The default drops points more than 0.5 m below the floor.
        crop_high_m: Upper corner; the default drops points above 2.5 m (a ceiling).
        floor_threshold_m: RANSAC inlier distance of the floor [m].
        floor_height_range_m: Where the floor's height at x = y = 0 may lie [m], or None.
        cluster_tolerance_m: Euclidean clustering's neighbour distance [m].
        cluster_coarse_voxel_m: The clustering links the centroids of this coarser voxel
            grid [m] (None: the points themselves; see
            :func:`perception.clustering.euclidean_clusters`).
        min_cluster_points: Smallest cluster kept.
    """

    smooth: bool = True
    voxel_m: float = VOXEL_M
    crop_low_m: tuple[float, float, float] = (-np.inf, -np.inf, -0.5)
    crop_high_m: tuple[float, float, float] = (np.inf, np.inf, 2.5)
    floor_threshold_m: float = FLOOR_THRESHOLD_M
    floor_height_range_m: tuple[float, float] | None = (-0.3, 0.3)
    cluster_tolerance_m: float = CLUSTER_TOLERANCE_M
    cluster_coarse_voxel_m: float | None = 0.02
    min_cluster_points: int = MIN_CLUSTER_POINTS


@dataclass(frozen=True)
class Frame:
    """What one frame gives.

    Attributes:
        world_points_m: The voxel-filtered, cropped cloud (N, 3) [m], world.
        floor: The floor plane, or None when none was found.
        clusters: The points of each cluster off the floor, largest first.
    """

    world_points_m: np.ndarray
    floor: Plane | None
    clusters: list[np.ndarray] = field(default_factory=list)


def process_depth(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    world_from_camera,
    rng: np.random.Generator,
    params: FrameParams = FrameParams(),
) -> Frame:
    """The floor and the clusters of one depth image seen from ``world_from_camera``."""
    if params.smooth:
        depth_m = smooth_depth(depth_m, intrinsics)
    points = voxel_downsample(depth_to_world_points(depth_m, intrinsics, world_from_camera),
                              params.voxel_m)
    points = points[box_mask(points, params.crop_low_m, params.crop_high_m)]
    left, floor, _ = remove_planes(
        points, rng, threshold_m=params.floor_threshold_m,
        height_range_m=params.floor_height_range_m,
    )
    labels = euclidean_clusters(
        left, params.cluster_tolerance_m, params.min_cluster_points, params.cluster_coarse_voxel_m
    )
    return Frame(world_points_m=points, floor=floor, clusters=split_clusters(left, labels))
