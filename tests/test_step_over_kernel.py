"""The compiled raised-swing design (planner.step_over_kernel) equals, to the bit, the numpy
composition it replaced: the extent along the foot's strip (astar_swing.strip_interval),
square crossings of elongated obstacles, and step_over.design_step_over_batch. dz and dy
become step costs and footholds, so equality, not closeness, is asserted. Random steps
(fixed seeds) across the step-over courses, a yawed bar and posts."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from planner.astar_swing import (
    COS_MAX_CROSSING,
    ELONGATED_RATIO,
    STRIP_HALF_WIDTH_M,
    SwingSamples,
    raise_swings,
    strip_interval,
    swing_hits,
)
from planner.foothold_validity import ObstacleMap
from planner.step_over import design_step_over_batch
from planner.swing_parameters import NOMINAL_DZ_M
from scenes import load_scene, parse_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"


def _numpy_raise(m: ObstacleMap, lx, ly, ex, ey, hits):
    """The numpy formulation of the raised swings."""
    length = np.hypot(ex, ey)
    ux, uy = ex / np.maximum(length, 1e-9), ey / np.maximum(length, 1e-9)
    used = np.flatnonzero(hits.any(axis=0))
    k = len(ex)
    start, end, top = (np.zeros((k, len(used))) for _ in range(3))
    square_on = np.ones(k, dtype=bool)
    for col, j in enumerate(used):
        shape = m.shapes[j]
        start[:, col], end[:, col] = strip_interval(
            shape.vertices, shape.radius, lx, ly, ux, uy, STRIP_HALF_WIDTH_M
        )
        top[:, col] = shape.z_high
        if shape.elongation >= ELONGATED_RATIO:
            nx, ny = shape.crossing_normal
            square_on &= (np.abs(ux * nx + uy * ny) >= COS_MAX_CROSSING) | ~hits[:, j]
    ok, dz, dy = design_step_over_batch(length, start, end, top, hits[:, used])
    return ok & (length > 1e-6) & square_on, dz, dy


def _yawed_course():
    data = {
        "seed": 0,
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"pose": [3.0, 0.0, 0.0], "velocity": 0.35},
        "obstacles": [
            {"shape": "box", "size": [0.08, 2.0, 0.1], "pos": [1.0, 0.0, 0.05], "yaw": 0.3},
            {"shape": "cylinder", "radius": 0.05, "length": 0.12, "pos": [2.0, 0.3, 0.06]},
            {"shape": "box", "size": [0.4, 0.4, 0.06], "pos": [2.2, -0.4, 0.03]},
        ],
    }
    return parse_scene(data, source="yawed", folder=SCENES)


@pytest.mark.parametrize(
    "scene",
    ["bar_step_over", "step_over_two_bars", "step_over_deep_block", "step_over_too_high", "yawed"],
)
def test_kernel_equals_the_numpy_design_to_the_bit(scene: str) -> None:
    sc = _yawed_course() if scene == "yawed" else load_scene(SCENES / f"{scene}.toml")
    m = ObstacleMap(sc.obstacles)
    samples = SwingSamples.at(8)
    rng = np.random.default_rng(len(scene))
    bbox = m.packed_shapes.bbox
    lo, hi = bbox[:, :2].min(axis=0) - 0.6, bbox[:, 2:].max(axis=0) + 0.6
    raised = 0
    for _ in range(40):
        lx, ly = rng.uniform(lo, hi)
        n = 200
        length = rng.uniform(0.0, 0.8, n)
        heading = rng.uniform(-math.pi, math.pi, n)
        ex, ey = length * np.cos(heading), length * np.sin(heading)
        dyaw = rng.uniform(-0.3, 0.3, n)
        hits = swing_hits(
            m, samples, lx, ly, 0.0, ex, ey, dyaw, np.full(n, NOMINAL_DZ_M), np.zeros(n)
        )
        j = np.flatnonzero(hits.any(axis=1))
        if len(j) == 0:
            continue
        ref = _numpy_raise(m, lx, ly, ex[j], ey[j], hits[j])
        got = raise_swings(m, lx, ly, ex[j], ey[j], hits[j])
        for a, b in zip(got, ref, strict=True):
            assert np.array_equal(a, b)
        raised += int(ref[0].sum())
    if scene == "step_over_too_high":
        assert raised == 0  # the bar is too high: every raised swing is rejected
    else:
        assert raised > 20  # designs were made, not only rejections
