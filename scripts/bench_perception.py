"""Benchmark of `perception`: per-frame time of each stage on a synthetic 640 x 480 view.

The scene: five boxes and a post on the floor 1.5 to 3.3 m ahead of Lola's head camera
(1.65 m up, looking 35 degrees down), rendered analytically by ray casting
(`perception.raycast`), then given the sensor's noise (`perception.depth_cloud.noisy_depth`,
a new seed per frame; not timed: it stands for the camera). Each frame is then processed
as the episode will (issue 17) and each stage is timed:

smooth (edge-preserving depth smoothing), cloud (depth image to world points), voxel
(1 cm grid), crop (box crop), floor (RANSAC, 200 hypotheses), cluster (Euclidean, 3 cm,
linking 2 cm voxel centroids), fit (volumes of all clusters, as a frame on its own
would), map (ObstacleMap.update: carving, association and the refits it needs); total is
the map's path, every stage but fit (the map fits its objects itself).

Printed: the median and the 90th percentile per stage over the frames [ms], the points
after each stage and the obstacles found. The times depend on what else the machine runs:
quote them with the machine's load (`uptime`).

Run: `python3 -m scripts.bench_perception [--frames 30]`
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from perception.cloud_filters import box_mask, voxel_downsample
from perception.clustering import euclidean_clusters, split_clusters
from perception.depth_cloud import XTION, depth_to_world_points, noisy_depth
from perception.depth_smoothing import smooth_depth
from perception.floor_ransac import remove_planes
from perception.obstacle_map import DepthView, ObstacleMap
from perception.raycast import look_at, render_depth
from perception.volume_fit import fit_clusters
from scenes.model import Obstacle

STAGES = ("smooth", "cloud", "voxel", "crop", "floor", "cluster", "fit", "map")
HEAD_M = (0.0, 0.0, 1.65)
SCENE = (
    Obstacle(name="b1", shape="box", pos=(1.6, 0.4, 0.15), yaw=0.2, size=(0.3, 0.4, 0.3)),
    Obstacle(name="b2", shape="box", pos=(2.2, -0.5, 0.25), yaw=-0.4, size=(0.4, 0.3, 0.5)),
    Obstacle(name="b3", shape="box", pos=(2.6, 0.6, 0.4), yaw=0.0, size=(0.5, 0.5, 0.8)),
    Obstacle(name="bar", shape="box", pos=(2.0, 0.0, 0.05), yaw=0.6, size=(0.05, 1.0, 0.1)),
    Obstacle(name="b4", shape="box", pos=(3.2, -0.2, 0.3), yaw=0.8, size=(0.6, 0.3, 0.6)),
    Obstacle(name="post", shape="cylinder", pos=(2.9, -0.9, 0.5), radius=0.08, length=1.0),
)


def run_frame(depth_m, pose, world_map, rng) -> tuple[dict[str, float], dict[str, int]]:
    """One frame through the stages: the time of each [s] and the counts after them."""
    times: dict[str, float] = {}
    t = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal t
        now = time.perf_counter()
        times[stage] = now - t
        t = now

    smoothed = smooth_depth(depth_m, XTION)
    lap("smooth")
    cloud = depth_to_world_points(smoothed, XTION, pose)
    lap("cloud")
    voxels = voxel_downsample(cloud)
    lap("voxel")
    cropped = voxels[box_mask(voxels, (-np.inf, -np.inf, -0.5), (np.inf, np.inf, 2.5))]
    lap("crop")
    left, floor, _ = remove_planes(cropped, rng)
    lap("floor")
    clusters = split_clusters(left, euclidean_clusters(left, coarse_voxel_m=0.02))
    lap("cluster")
    floor_z = float(floor.height_m(0.0, 0.0))
    volumes = fit_clusters(clusters, floor_z)
    lap("fit")
    world_map.update(DepthView(smoothed, XTION, pose), clusters, HEAD_M[:2], floor_z)
    lap("map")
    counts = {"pixels": int(np.count_nonzero(depth_m)), "cloud": len(cloud),
              "voxels": len(voxels), "off floor": len(left), "clusters": len(clusters),
              "volumes": len(volumes), "map": len(world_map.obstacles())}
    return times, counts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="frames timed (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed of the first frame")
    args = parser.parse_args(argv)
    pose = look_at(HEAD_M, [2.4, 0.0, 0.0])
    true_depth = render_depth(XTION, pose, SCENE)
    world_map = ObstacleMap()
    rows, counts = [], {}
    for k in range(args.frames + 1):  # the first frame warms up and is not counted
        depth = noisy_depth(true_depth, XTION, np.random.default_rng(args.seed + k))
        times, counts = run_frame(depth, pose, world_map, np.random.default_rng(k))
        if k:
            rows.append([times[s] for s in STAGES])
    ms = 1e3 * np.array(rows)
    print(f"perception, {args.frames} frames of {XTION.width_px}x{XTION.height_px}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numpy {np.__version__}")
    print(f"{'stage':8s} {'median ms':>10s} {'p90 ms':>8s}")
    for i, stage in enumerate(STAGES):
        print(f"{stage:8s} {np.median(ms[:, i]):10.1f} {np.percentile(ms[:, i], 90):8.1f}")
    total = ms[:, [i for i, s in enumerate(STAGES) if s != "fit"]].sum(axis=1)
    print(f"{'total':8s} {np.median(total):10.1f} {np.percentile(total, 90):8.1f}"
          "   (every stage but fit: the map fits its objects itself)")
    print("last frame: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
