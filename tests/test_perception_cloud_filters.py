"""Voxel-grid downsampling and the range/box crops."""

from __future__ import annotations

import numpy as np
import pytest

from perception.cloud_filters import box_mask, range_mask, voxel_downsample, voxel_keys
from perception.exceptions import PerceptionError


def _grid_cloud(rng: np.random.Generator, per_voxel: int) -> tuple[np.ndarray, np.ndarray]:
    """``per_voxel`` random points in each 1 cm voxel of a 10 x 10 x 10 cm cube, and each
    voxel's mean."""
    corners = np.stack(np.meshgrid(*[np.arange(10)] * 3, indexing="ij"), -1).reshape(-1, 3)
    offsets = rng.random((len(corners), per_voxel, 3))
    points = (corners[:, None, :] + offsets) * 0.01 + np.array([1.0, -2.0, 0.3])
    return points.reshape(-1, 3), points.mean(axis=1)


def test_one_centroid_per_occupied_voxel():
    points, means = _grid_cloud(np.random.default_rng(0), per_voxel=7)
    shuffled = points[np.random.default_rng(1).permutation(len(points))]
    centroids = voxel_downsample(shuffled, voxel_m=0.01)
    assert centroids.shape == (1000, 3)
    order = np.lexsort(means.T[::-1])
    np.testing.assert_allclose(centroids[np.lexsort(centroids.T[::-1])], means[order], atol=1e-12)
    # The output's order does not depend on the input's (the sums may differ by rounding).
    np.testing.assert_allclose(centroids, voxel_downsample(points, voxel_m=0.01), atol=1e-12)


def test_larger_voxels_and_sparse_voxels():
    points, _ = _grid_cloud(np.random.default_rng(0), per_voxel=3)
    assert len(voxel_downsample(points, voxel_m=0.02)) in range(125, 217)  # 5^3, or 6^3 cut
    lonely = np.vstack([points, [[5.0, 5.0, 5.0]]])
    assert len(voxel_downsample(lonely, 0.01)) == 1001
    assert len(voxel_downsample(lonely, 0.01, min_points_per_voxel=2)) == 1000
    assert voxel_downsample(np.zeros((0, 3))).shape == (0, 3)


def test_voxel_keys_name_the_cube():
    keys = voxel_keys(np.array([[0.001, 0.002, 0.003], [0.009, 0.0, 0.0], [0.011, 0.0, 0.0]]))
    assert keys[0] == keys[1] != keys[2]
    with pytest.raises(PerceptionError, match="crop it first or use larger voxels"):
        voxel_keys(np.array([[0.0, 0.0, 0.0], [30000.0, 0.0, 0.0]]))
    with pytest.raises(PerceptionError, match=r"shape \(N, 3\)"):
        voxel_downsample(np.zeros((4, 2)))


def test_range_and_box_crops():
    points = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0], [4.0, 0.0, 0.0]])
    np.testing.assert_array_equal(range_mask(points, (0, 0, 0), 0.8, 3.5), [0, 1, 1, 0])
    np.testing.assert_array_equal(
        box_mask(points, (-np.inf, -0.5, -1.0), (3.0, 0.5, 1.0)), [1, 1, 0, 0]
    )
    with pytest.raises(PerceptionError, match="low .* is above high"):
        box_mask(points, (1, 1, 1), (0, 0, 0))
