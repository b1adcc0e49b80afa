"""The obstacle map: keeps what left the view, merges views, carves what a view shows free.

Views are analytic depth images from a head camera (noise-free unless the test says so),
processed by `perception.pipeline.process_depth`; the robot stands at the origin unless a
test moves it.
"""

from __future__ import annotations

import numpy as np
import pytest
from perception_views import BOX, HEAD_HEIGHT_M, view_depth

from perception.containment import points_inside, volume_m3
from perception.depth_cloud import XTION
from perception.exceptions import PerceptionError
from perception.obstacle_map import DepthView, MapParams, ObstacleMap
from perception.pipeline import FrameParams, process_depth
from perception.raycast import look_at
from scenes.model import Obstacle

AHEAD = look_at([0.0, 0.0, HEAD_HEIGHT_M], [2.0, 0.0, 0.2])  # the box in the middle
AWAY = look_at([0.0, 0.0, HEAD_HEIGHT_M], [0.5, 2.0, 0.2])  # turned left: the box is out
TALL = Obstacle(name="tall", shape="box", pos=(2.6, 0.0, 1.0), size=(0.5, 0.8, 2.0))


def _update(world_map, obstacles, pose, robot_xy=(0.0, 0.0), noise_seed=None):
    rng = None if noise_seed is None else np.random.default_rng(noise_seed)
    depth = view_depth(list(obstacles), pose, rng)
    # view_depth has smoothed a noisy image already; a noise-free one needs no smoothing.
    frame = process_depth(depth, XTION, pose, np.random.default_rng(0), FrameParams(smooth=False))
    floor_z = None if frame.floor is None else float(frame.floor.height_m(0.0, 0.0))
    view = DepthView(depth, XTION, pose)
    return world_map.update(view, frame.clusters, robot_xy, floor_z), frame


def _covers(volumes, target, fraction):
    rng = np.random.default_rng(0)
    centre = np.array(target.pos)
    half = 0.5 * np.array(target.size)
    samples = rng.uniform(centre - half, centre + half, size=(20_000, 3))
    samples = samples[points_inside(target, samples, 0.0)]
    inside = np.any([points_inside(v, samples, 0.0) for v in volumes], axis=0)
    return inside.mean() >= fraction


@pytest.mark.parametrize("noise_seed", [None, 3])
def test_an_object_that_left_the_view_stays(noise_seed):
    world_map = ObstacleMap()
    seen, frame = _update(world_map, [BOX], AHEAD, noise_seed=noise_seed)
    assert len(seen) == 1 and _covers(seen, BOX, 0.98)
    assert points_inside(seen[0], frame.clusters[0]).all()
    again, _ = _update(world_map, [BOX], AWAY, noise_seed=noise_seed)
    assert again == seen
    # Repeated noisy views of the same box carve nothing of it (no false "free").
    for k in range(3):
        still, _ = _update(world_map, [BOX], AHEAD, noise_seed=None if noise_seed is None else k)
        assert len(still) == 1 and _covers(still, BOX, 0.98)


@pytest.mark.parametrize("noise_seed", [None, 3])
def test_a_later_view_showing_the_space_free_drops_it(noise_seed):
    world_map = ObstacleMap()
    assert len(_update(world_map, [BOX], AHEAD, noise_seed=noise_seed)[0]) == 1
    # The box is gone: the camera sees the floor through where it stood.
    assert _update(world_map, [], AHEAD, noise_seed=noise_seed)[0] == []


def test_the_frozen_zone_keeps_what_the_camera_cannot_check():
    world_map = ObstacleMap()
    seen, _ = _update(world_map, [BOX], AHEAD)
    # The robot has walked up to the box (within 1.2 m of all of it): nothing is carved.
    kept, _ = _update(world_map, [], AHEAD, robot_xy=(1.4, 0.0))
    assert kept == seen
    unfrozen = ObstacleMap(MapParams(frozen_radius_m=0.2))
    _update(unfrozen, [BOX], AHEAD)
    assert _update(unfrozen, [], AHEAD, robot_xy=(1.4, 0.0))[0] == []


def test_an_occluded_object_is_kept():
    world_map = ObstacleMap()
    _update(world_map, [BOX], AHEAD)
    screen = Obstacle(name="screen", shape="box", pos=(1.2, 0.0, 0.6), size=(0.1, 1.2, 1.2))
    seen, _ = _update(world_map, [screen], AHEAD)  # the box is gone, but hidden: no evidence
    assert len(seen) == 2 and _covers(seen, BOX, 0.98)


def test_two_views_of_one_object_merge_and_grow_it():
    world_map = ObstacleMap()
    front_pose = look_at([0.6, 0.0, HEAD_HEIGHT_M], [2.35, 0.0, 0.9])
    side_pose = look_at([2.6, -1.8, HEAD_HEIGHT_M], [2.6, -0.4, 0.9])
    (front,), front_frame = _update(world_map, [TALL], front_pose)
    assert front.size[0] < 0.02  # from the front only a slab (see the volume fit's tests)
    merged, side_frame = _update(world_map, [TALL], side_pose, robot_xy=(2.6, -1.8))
    assert len(merged) == 1 and merged[0].name == front.name
    assert volume_m3(merged[0]) > 10.0 * volume_m3(front)
    for frame in (front_frame, side_frame):
        assert points_inside(merged[0], frame.clusters[0]).all()
    assert (np.sort(merged[0].size[:2]) > [0.49, 0.79]).all()  # both faces' extents


def test_a_moving_box_is_followed_by_replacement():
    world_map = ObstacleMap()
    start = Obstacle(name="cart", shape="box", pos=(2.0, 0.3, 0.2), size=(0.4, 0.4, 0.4))
    moved = Obstacle(name="cart", shape="box", pos=(2.0, -0.05, 0.2), size=(0.4, 0.4, 0.4))
    _update(world_map, [start], AHEAD)
    (now,), frame = _update(world_map, [moved], AHEAD)
    assert now.pos[1] == pytest.approx(-0.05, abs=0.03)  # the old place was carved
    assert points_inside(now, frame.clusters[0]).all()
    assert volume_m3(now) < 1.5 * volume_m3(moved) and now.velocity == (0.0, 0.0)


def test_bad_robot_position():
    with pytest.raises(PerceptionError, match=r"robot_xy_m must be \(x, y\)"):
        ObstacleMap().update(DepthView(np.zeros((480, 640)), XTION, AHEAD), [], (0.0, 0.0, 0.0))
