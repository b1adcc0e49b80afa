"""The floor by RANSAC, seen by a tilted camera, with and without noise."""

from __future__ import annotations

import numpy as np
import pytest
from perception_views import BOX, HEAD_HEIGHT_M

from perception.cloud_filters import voxel_downsample
from perception.depth_cloud import XTION, depth_to_world_points, noisy_depth
from perception.exceptions import PerceptionError
from perception.floor_ransac import fit_plane_ransac, remove_planes
from perception.raycast import look_at, render_depth
from scenes.model import Obstacle

WALL = Obstacle(name="wall", shape="box", pos=(2.6, 0.0, 1.0), size=(0.1, 4.0, 2.0))
WALL_FACE_X_M = 2.55


def _tilted_view() -> np.ndarray:
    """A head camera looking down at about 35 degrees and rolled by 12 degrees, so the floor
    runs slanted through the image."""
    pose = look_at([0.0, 0.3, HEAD_HEIGHT_M], [2.2, 0.0, 0.0])
    c, s = np.cos(np.radians(12.0)), np.sin(np.radians(12.0))
    pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pose


def _cloud(noise_seed: int | None, obstacles=(BOX,), pose=None) -> np.ndarray:
    pose = _tilted_view() if pose is None else pose
    depth = render_depth(XTION, pose, list(obstacles))
    if noise_seed is not None:
        depth = noisy_depth(depth, XTION, np.random.default_rng(noise_seed))
    return voxel_downsample(depth_to_world_points(depth, XTION, pose))


@pytest.mark.parametrize("noise_seed", [None, 5])
def test_the_floor_is_found_and_removed_from_a_tilted_view(noise_seed):
    points = _cloud(noise_seed)
    plane, inliers = fit_plane_ransac(points, np.random.default_rng(0))
    assert np.degrees(np.arccos(plane.normal[2])) < 0.5
    assert abs(plane.height_m(0.0, 0.0)) < 0.003
    on_floor = np.abs(points[:, 2]) < 0.01
    on_box = points[:, 2] > 0.05
    assert inliers[on_floor].mean() > 0.99
    assert not inliers[on_box].any()
    left, floor, _ = remove_planes(points, np.random.default_rng(0))
    assert floor.normal[2] > 0.99
    assert len(left) == np.count_nonzero(~inliers)
    assert (left[:, 2] > 0.035).all()  # what is left stands above the 4 cm threshold (noise)


def test_ransac_is_deterministic_given_the_generator():
    points = _cloud(5)
    a = fit_plane_ransac(points, np.random.default_rng(11))
    b = fit_plane_ransac(points, np.random.default_rng(11))
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[0].normal, b[0].normal)


def test_the_vertical_prior_prefers_the_floor_to_a_larger_wall():
    # Looking ahead more than down: the wall fills more of the image than the floor.
    points = _cloud(None, obstacles=(BOX, WALL), pose=look_at([0.0, 0.3, HEAD_HEIGHT_M],
                                                              [2.5, 0.0, 0.6]))
    wall_side = np.abs(points[:, 0] - WALL_FACE_X_M) < 0.01
    assert wall_side.sum() > (np.abs(points[:, 2]) < 0.01).sum()  # the wall has more points
    plane, _ = fit_plane_ransac(points, np.random.default_rng(0))
    assert plane.normal[2] > 0.99
    wall, wall_inliers = fit_plane_ransac(points, np.random.default_rng(0), max_tilt_rad=None)
    assert abs(wall.normal[0]) > 0.99 and wall_inliers[wall_side].all()
    left, _, extra = remove_planes(points, np.random.default_rng(0), extra_planes=1)
    assert len(extra) == 1 and not (np.abs(left[:, 0] - WALL_FACE_X_M) < 0.01).any()


def test_bad_input_and_no_plane():
    plane, inliers = fit_plane_ransac(np.zeros((2, 3)), np.random.default_rng(0))
    assert plane is None and not inliers.any()
    wall_only = _cloud(None, obstacles=(WALL,))
    wall_only = wall_only[wall_only[:, 2] > 0.2]
    plane, _ = fit_plane_ransac(wall_only, np.random.default_rng(0), height_range_m=(-0.1, 0.1))
    assert plane is None
    with pytest.raises(PerceptionError, match="numpy.random.Generator"):
        fit_plane_ransac(wall_only, 0)
