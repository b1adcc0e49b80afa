"""The depth camera model: intrinsics, frames, back-projection, noise model, ray casting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from perception_views import BOX, CYLINDER, SPHERE, view_around

from perception.containment import outside_distance_m
from perception.depth_cloud import (
    DEPTH_NOISE_K_PER_M,
    XTION,
    CameraIntrinsics,
    camera_to_world,
    depth_to_camera_points,
    depth_to_world_points,
    edge_mask,
    noisy_depth,
    world_to_pixels,
)
from perception.exceptions import PerceptionError
from perception.raycast import look_at, render_depth


def test_xtion_intrinsics_follow_the_fields_of_view():
    assert (XTION.width_px, XTION.height_px) == (640, 480)
    assert XTION.fx_px == pytest.approx(320.0 / math.tan(math.radians(29.0)), rel=1e-12)
    assert XTION.fy_px == pytest.approx(240.0 / math.tan(math.radians(22.5)), rel=1e-12)
    assert (XTION.min_range_m, XTION.max_range_m) == (0.8, 3.5)
    with pytest.raises(PerceptionError, match="hfov_rad"):
        CameraIntrinsics.from_fov(640, 480, 4.0, 0.8, 0.8, 3.5)


def test_camera_frame_is_mujocos_y_up_looking_along_minus_z():
    depth = np.full((XTION.height_px, XTION.width_px), 2.0)
    points = depth_to_camera_points(depth, XTION).reshape(XTION.height_px, XTION.width_px, 3)
    np.testing.assert_allclose(points[..., 2], -2.0, atol=1e-12)  # in front is -z
    top_left, bottom_right = points[0, 0], points[-1, -1]
    assert top_left[0] < 0.0 < top_left[1]  # the image's top left is left (-x) and up (+y)
    assert bottom_right[1] < 0.0 < bottom_right[0]
    # The image's corners lie on the field of view's edges.
    assert math.atan2(-top_left[0], 2.0) == pytest.approx(
        math.atan(319.5 / XTION.fx_px), rel=1e-12
    )


def test_invalid_and_out_of_range_pixels_are_dropped():
    depth = np.full((XTION.height_px, XTION.width_px), 2.0)
    depth[0, :10] = 0.0
    depth[1, :10] = np.nan
    depth[2, :10] = 0.5  # nearer than 0.8 m
    depth[3, :10] = 4.0  # beyond 3.5 m
    points = depth_to_camera_points(depth, XTION)
    assert len(points) == depth.size - 40
    np.testing.assert_allclose(points[:, 2], -2.0)
    with pytest.raises(PerceptionError, match=r"\(H, W\) = \(480, 640\)"):
        depth_to_camera_points(np.zeros((640, 480)), XTION)


def test_world_points_lie_on_the_rendered_surfaces():
    for shape in (BOX, CYLINDER, SPHERE):
        pose = view_around(shape, np.pi + 0.3)
        depth = render_depth(XTION, pose, [shape], floor_z_m=None)
        points = depth_to_world_points(depth, XTION, pose)
        assert len(points) > 1000
        np.testing.assert_allclose(outside_distance_m(shape, points), 0.0, atol=1e-9)


def test_pose_as_matrix_or_pair_and_the_inverse_projection():
    pose = look_at([0.3, -0.2, 1.6], [2.0, 0.5, 0.0])
    depth = render_depth(XTION, pose, [BOX])
    world = depth_to_world_points(depth, XTION, pose)
    camera = depth_to_camera_points(depth, XTION)
    np.testing.assert_allclose(camera_to_world(camera, (pose[:3, :3], pose[:3, 3])), world)
    u, v, z = world_to_pixels(world, XTION, pose)
    rows, cols = np.nonzero(np.isfinite(depth) & (depth >= 0.8) & (depth <= 3.5))
    np.testing.assert_allclose(u, cols, atol=1e-6)
    np.testing.assert_allclose(v, rows, atol=1e-6)
    np.testing.assert_allclose(z, depth[rows, cols], atol=1e-9)
    with pytest.raises(PerceptionError, match="4x4 transform or a pair"):
        camera_to_world(camera, np.eye(3))
    with pytest.raises(PerceptionError, match="not a rotation"):
        camera_to_world(camera, 2.0 * np.eye(4))


def test_noise_sigma_grows_with_the_square_of_the_depth():
    rng = np.random.default_rng(3)
    for z in (1.0, 2.0, 3.0):
        depth = np.full((XTION.height_px, XTION.width_px), z)
        error = noisy_depth(depth, XTION, rng, edge_dropout=0.0) - z
        kept = np.abs(error) < 0.5  # the few noisy pixels past the range read 0
        assert np.std(error[kept]) == pytest.approx(DEPTH_NOISE_K_PER_M * z * z, rel=0.02)
        assert abs(np.mean(error[kept])) < 1e-4


def test_noise_drops_edges_and_range_and_is_seeded():
    depth = np.full((XTION.height_px, XTION.width_px), 2.0)
    depth[:, 320:] = 3.0  # a 1 m step between columns 319 and 320
    depth[:40] = 3.45  # near the far limit: noise pushes some past 3.5 m
    depth[-10:] = np.inf  # no return
    edge = edge_mask(depth)
    assert edge[100:400, 319].all() and edge[100:400, 320].all() and not edge[100:400, 330].any()
    noisy = noisy_depth(depth, XTION, np.random.default_rng(7), edge_dropout=0.5)
    dropped = noisy[100:400, 319:321] == 0.0
    assert 0.4 < dropped.mean() < 0.6
    assert (noisy[-10:] == 0.0).all()
    assert 0.01 < (noisy[:40] == 0.0).mean() < 0.5  # beyond 3.5 m reads "no measurement"
    again = noisy_depth(depth, XTION, np.random.default_rng(7), edge_dropout=0.5)
    np.testing.assert_array_equal(noisy, again)
    assert not np.array_equal(noisy, noisy_depth(depth, XTION, np.random.default_rng(8)))
    with pytest.raises(PerceptionError, match="numpy.random.Generator"):
        noisy_depth(depth, XTION, 7)
