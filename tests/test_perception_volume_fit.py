"""Volumes fitted to clusters: every point inside, and close to the true shape.

The clusters come from analytic depth images of one object (box, vertical cylinder, yawed
bar 0.05 x 1.0 x 0.1 m at yaw 0.6 rad, sphere) seen by a head camera 1.4 m away from one,
two or three sides 120 degrees apart, with or without the noise model (then smoothed as
the pipeline does), through the voxel grid and the floor RANSAC. Tolerances: containment
to 1e-9 m; the volume at most 1.5 times the true one from two or three sides (1.6 for the
noisy bar, see below); the true body covered to 99 % (noise-free) or 98 % (noisy), checked
on 200,000 random points inside it.
"""

from __future__ import annotations

import numpy as np
import pytest
from perception_views import HEAD_HEIGHT_M, SHAPES, object_cluster, sides

from perception.containment import points_inside, volume_m3
from perception.exceptions import PerceptionError
from perception.raycast import look_at
from perception.volume_fit import (
    FitParams,
    candidate_shapes,
    fit_box,
    fit_capsule,
    fit_cluster,
    fit_sphere,
    fit_vertical_cylinder,
)
from scenes.model import Obstacle

#: The shape each body is fitted with, seen from two or three sides.
EXPECTED_SHAPE = {"box": "box", "cylinder": "cylinder", "bar": "box", "sphere": "sphere"}
#: The noisy bar is the exception to 1.5: 5 cm thin, every mm of noise and inflation on its
#: sides costs 4 % of its volume (measured over seeds 0-4: 1.38-1.42 from two sides,
#: 1.45-1.52 from three).
RATIO_LIMIT = {("bar", True): 1.6}


def _inside_any(volumes: list[Obstacle], points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    return np.any([points_inside(v, points, tol) for v in volumes], axis=0)


def _coverage(target: Obstacle, volumes: list[Obstacle]) -> float:
    """The fraction of the true body inside the fitted volumes (random points inside it)."""
    rng = np.random.default_rng(0)
    centre = np.array(target.pos)
    samples = rng.uniform(centre - 0.6, centre + 0.6, size=(200_000, 3))
    samples = samples[points_inside(target, samples, 0.0)]
    return float(_inside_any(volumes, samples, 0.0).mean())


@pytest.mark.parametrize("n_views", [2, 3])
@pytest.mark.parametrize("noisy", [False, True])
@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_seen_from_two_or_three_sides(shape, noisy, n_views):
    target = SHAPES[shape]
    rng = np.random.default_rng(20) if noisy else None
    cluster, floor_z = object_cluster([target], sides(target, n_views), rng)
    volumes = fit_cluster(cluster, "seen", floor_z)
    assert _inside_any(volumes, cluster).all()
    assert [v.shape for v in volumes] == [EXPECTED_SHAPE[shape]]
    ratio = sum(volume_m3(v) for v in volumes) / volume_m3(target)
    assert ratio <= RATIO_LIMIT.get((shape, noisy), 1.5)
    assert _coverage(target, volumes) >= (0.98 if noisy else 0.99)


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_seen_from_one_side_every_point_is_inside(shape):
    """From one side: the head camera looks down on these low bodies, so it sees their tops
    and the fit comes out nearly whole (noise-free: box 1.05, cylinder 1.09, bar 1.21,
    sphere 1.06 times the true volume, all covered to 99 %). With noise the box, the
    cylinder and the bar stay so; the sphere, seen as a noisy cap, can come out as a box
    covering only 89 % of it (not tested)."""
    target = SHAPES[shape]
    cluster, floor_z = object_cluster([target], sides(target, 1), None)
    volumes = fit_cluster(cluster, "seen", floor_z)
    assert _inside_any(volumes, cluster).all()
    assert sum(volume_m3(v) for v in volumes) / volume_m3(target) <= 1.5
    assert _coverage(target, volumes) >= 0.99


def test_a_box_taller_than_the_camera_seen_from_the_front_is_a_slab():
    """What the fit does not invent: the back of a body seen only from the front. A wall of
    a box, 0.5 m deep and 2 m tall (above the 1.65 m head), shows its front face only; the
    fit is a slab as deep as the noise-free points (+ inflation) and the merge of a later
    view grows it (`test_perception_obstacle_map`)."""
    tall = Obstacle(name="tall", shape="box", pos=(2.6, 0.0, 1.0), size=(0.5, 0.8, 2.0))
    pose = look_at([0.6, 0.0, HEAD_HEIGHT_M], [2.35, 0.0, 0.9])
    cluster, floor_z = object_cluster([tall], [pose], None)
    (volume,) = fit_cluster(cluster, "seen", floor_z)
    assert _inside_any([volume], cluster).all()
    assert volume.shape == "box" and volume.size[0] < 0.02  # the front face and inflation
    assert volume.pos[2] - 0.5 * volume.size[2] <= floor_z + 1e-9  # down to the floor


def test_the_bottom_reaches_the_floor_the_ransac_cut_away():
    target = SHAPES["box"]
    cluster, floor_z = object_cluster([target], sides(target, 2), None)
    assert cluster[:, 2].min() > 0.035  # the floor RANSAC took the lowest 4 cm
    (standing,) = fit_cluster(cluster, "seen", floor_z)
    assert standing.pos[2] - 0.5 * standing.size[2] == pytest.approx(floor_z, abs=1e-9)
    (floating,) = fit_cluster(cluster, "seen", floor_z_m=None)
    assert floating.pos[2] - 0.5 * floating.size[2] > 0.03


def test_two_boxes_in_one_cluster_are_cut_in_two():
    """An L of a long low box and a post touching its end: one cluster; the cut along the
    principal axis pays (the halves' volumes add to less than 0.8 of the single one's)."""
    long_box = Obstacle(name="long", shape="box", pos=(2.0, 0.0, 0.1), size=(0.3, 1.2, 0.2))
    post = Obstacle(name="post", shape="box", pos=(2.0, 0.7, 0.6), size=(0.3, 0.2, 1.2))
    poses = [look_at([0.6, 0.3, HEAD_HEIGHT_M], [2.0, 0.3, 0.3]),
             look_at([2.0, -1.2, HEAD_HEIGHT_M], [2.0, 0.3, 0.3])]
    cluster, floor_z = object_cluster([long_box, post], poses, None)
    volumes = fit_cluster(cluster, "seen", floor_z)
    assert [v.name for v in volumes] == ["seen_a", "seen_b"]
    assert _inside_any(volumes, cluster).all()
    single = fit_cluster(cluster, "one", floor_z, FitParams(split_min_extent_m=100.0))
    assert sum(volume_m3(v) for v in volumes) < 0.8 * volume_m3(single[0])


def test_each_fitter_contains_random_clouds_and_the_shape_gate():
    rng = np.random.default_rng(1)
    # A log lying along a tilted axis: elongated, so the capsule is a candidate.
    axis = np.array([0.8, 0.5, 0.2]) / np.linalg.norm([0.8, 0.5, 0.2])
    log = rng.normal(size=(500, 3)) * [0.6, 0.04, 0.04]
    log = np.column_stack([log[:, 0], log[:, 1], log[:, 2]]) @ np.linalg.qr(
        np.column_stack([axis, rng.normal(size=(3, 2))])
    )[0].T + [1.0, 2.0, 0.5]
    ball = rng.normal(size=(500, 3)) * 0.1 + [0.0, 0.0, 1.0]
    assert "capsule" in candidate_shapes(log) and "sphere" not in candidate_shapes(log)
    assert "sphere" in candidate_shapes(ball) and "capsule" not in candidate_shapes(ball)
    for points in (log, ball):
        for fitter in (fit_box, fit_vertical_cylinder, fit_capsule, fit_sphere):
            volume = fitter(points, "v", 1e-6)
            assert points_inside(volume, points, 1e-9).all(), fitter.__name__
    capsule = fit_capsule(log, "v", 0.004)
    assert abs(np.dot(capsule.axis_world(), axis)) > 0.99
    assert volume_m3(capsule) < volume_m3(fit_sphere(log, "v", 0.004))


def test_bad_input():
    with pytest.raises(PerceptionError, match="at least 4"):
        fit_cluster(np.zeros((3, 3)), "x")
    with pytest.raises(PerceptionError, match="inflation_m must be > 0"):
        FitParams(inflation_m=0.0)
