"""Euclidean clustering: objects 10 cm apart come out apart, small clusters are noise."""

from __future__ import annotations

import numpy as np
import pytest
from perception_views import view_around

from perception.cloud_filters import voxel_downsample
from perception.clustering import NOISE, euclidean_clusters, split_clusters
from perception.containment import outside_distance_m
from perception.depth_cloud import XTION, depth_to_world_points, noisy_depth
from perception.depth_smoothing import smooth_depth
from perception.exceptions import PerceptionError
from perception.floor_ransac import remove_planes
from perception.raycast import render_depth
from scenes.model import Obstacle

# Two boxes with 10 cm between their facing sides, seen from the front at an angle.
LEFT = Obstacle(name="left", shape="box", pos=(2.0, 0.2, 0.2), size=(0.3, 0.3, 0.4))
RIGHT = Obstacle(name="right", shape="box", pos=(2.0, -0.2, 0.15), size=(0.3, 0.3, 0.3))


@pytest.mark.parametrize("coarse_voxel_m", [None, 0.02])
@pytest.mark.parametrize("noise_seed", [None, 2])
def test_two_boxes_10_cm_apart_are_two_clusters(noise_seed, coarse_voxel_m):
    pose = view_around(LEFT, np.pi + 0.5)
    depth = render_depth(XTION, pose, [LEFT, RIGHT])
    if noise_seed is not None:
        depth = smooth_depth(noisy_depth(depth, XTION, np.random.default_rng(noise_seed)), XTION)
    points = voxel_downsample(depth_to_world_points(depth, XTION, pose))
    left, _, _ = remove_planes(points, np.random.default_rng(0))
    labels = euclidean_clusters(left, coarse_voxel_m=coarse_voxel_m)
    clusters = split_clusters(left, labels)
    assert len(clusters) == 2
    for cluster in clusters:
        near_left = outside_distance_m(LEFT, cluster) < 0.03
        near_right = outside_distance_m(RIGHT, cluster) < 0.03
        assert near_left.all() != near_right.all() and not (near_left & near_right).any()
    assert len(clusters[0]) >= len(clusters[1])  # largest first


def test_small_clusters_are_noise_and_chains_join():
    rng = np.random.default_rng(0)
    chain = np.column_stack([np.arange(100) * 0.02, np.zeros(100), np.zeros(100)])
    blob = rng.normal([5.0, 0.0, 0.0], 0.005, size=(10, 3))
    labels = euclidean_clusters(np.vstack([chain, blob]), tolerance_m=0.03, min_points=30)
    assert (labels[:100] == 0).all()  # 2 cm steps chain into one cluster, 2 m long
    assert (labels[100:] == NOISE).all()
    assert split_clusters(blob, np.full(10, NOISE)) == []
    # Linking 2 cm voxel centroids agrees on a 1 cm cloud (the voxel grid's density); a
    # chain as sparse as the one above, nearly at the tolerance, may break there.
    dense = np.column_stack([np.arange(200) * 0.01, np.zeros(200), np.zeros(200)])
    coarse = euclidean_clusters(np.vstack([dense, blob]), 0.03, 30, coarse_voxel_m=0.02)
    np.testing.assert_array_equal(coarse, np.r_[np.zeros(200, int), np.full(10, NOISE)])
    with pytest.raises(PerceptionError, match="tolerance_m > 0"):
        euclidean_clusters(chain, tolerance_m=0.0)
    with pytest.raises(PerceptionError, match=r"coarse_voxel_m must be in \(0, tolerance_m"):
        euclidean_clusters(chain, coarse_voxel_m=0.05)
