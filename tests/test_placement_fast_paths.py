"""The fast paths of the compiled placement test (planner.footprint_kernels.placeable_steps)
are conservative, and used: the sole-frame raster (ObstacleMap.near_frames) never calls a
colliding swing sole clear, the bound `surely_apart` never calls touching soles apart, and
with either made to lie the results change (so they are consulted)."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from planner.foothold_validity import ObstacleMap
from planner.footprint_kernels import _apart, placeable_steps, surely_apart
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"
N_SOLES = 10_000


@pytest.mark.parametrize("scene", ["clutter", "paper_experiment", "step_over_two_bars"])
def test_frame_raster_is_conservative(scene: str) -> None:
    """On 10^4 random sole frames (fixed seed) none is clear by the frame raster where the
    exact swing test (every shape, no raster, no z) finds a collision."""
    m = ObstacleMap(load_scene(SCENES / f"{scene}.toml").obstacles)
    rng = np.random.default_rng(5)
    bbox = m.packed_shapes.bbox
    lo, hi = bbox[:, :2].min(axis=0) - 0.4, bbox[:, 2:].max(axis=0) + 0.4
    x, y = rng.uniform(lo[0], hi[0], N_SOLES), rng.uniform(lo[1], hi[1], N_SOLES)
    yaw = rng.uniform(-math.pi, math.pi, N_SOLES)
    frames = m.near_frames(m._swept_distance, m.swing_margin_m)
    index, inside = m._cell_index(x, y)
    clear = inside & ~frames[index]
    every = np.ones(len(m.shapes), dtype=bool)
    exact = m._collisions(x, y, yaw, m.swing_margin_m, None, None, every, None).any(axis=1)
    assert not (clear & exact).any()
    assert clear.sum() > 1000 and exact.sum() > 100  # neither side is empty


def test_surely_apart_is_conservative() -> None:
    """On 10^5 random pairs of soles near each other (fixed seed), `surely_apart` is True
    only where the exact separating-axis gap test `_apart` is, and True often."""
    from planner.foothold_validity import SOLE_CENTRE_FORWARD_M

    m = ObstacleMap(())
    sole = m.packed_shapes.sole
    rng = np.random.default_rng(7)
    sure = 0
    for _ in range(100_000):
        syaw, yaw = rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)
        if rng.random() < 0.7:
            yaw = syaw + rng.normal(0.0, 0.3)
        scx, scy = rng.uniform(-0.1, 0.1, 2)
        fx, fy = scx + rng.uniform(-0.5, 0.5), scy + rng.uniform(-0.5, 0.5)
        gap = rng.choice([0.0, 0.04])
        offset = rng.choice([0.0, abs(SOLE_CENTRE_FORWARD_M)])
        cx = fx + offset * math.copysign(1.0, SOLE_CENTRE_FORWARD_M) * math.cos(yaw)
        cy = fy + offset * math.copysign(1.0, SOLE_CENTRE_FORWARD_M) * math.sin(yaw)
        cs, ss = math.cos(syaw), math.sin(syaw)
        if surely_apart(fx, fy, yaw, scx, scy, cs, ss, syaw, gap, sole, offset, 1e-9):
            sure += 1
            assert _apart(cx, cy, yaw, scx, scy, cs, ss, syaw, gap, sole)
    assert sure > 20_000


def _placements(m: ObstacleMap, maps, checks, seed: int):
    """placeable_steps of 40 random stances with steps ahead and aside (fixed seed)."""
    rng = np.random.default_rng(seed)
    bbox = m.packed_shapes.bbox
    lo, hi = bbox[:, :2].min(axis=0) - 0.3, bbox[:, 2:].max(axis=0) + 0.3
    fwd, lat = np.meshgrid(np.linspace(-0.1, 0.35, 10), np.linspace(0.15, 0.3, 6))
    line = np.linspace(0.1, 0.9, 8)
    z_line = 0.03 * np.sin(np.pi * line)
    out = []
    for _ in range(40):
        x, y = rng.uniform(lo, hi)
        yaw = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        turn = rng.uniform(-0.3, 0.3, fwd.size)
        cx = x + c * fwd.ravel() - s * lat.ravel()
        cy = y + s * fwd.ravel() + c * lat.ravel()
        cyaw = yaw + turn
        lift = np.array([x - 0.2 * c - 0.19 * s, y - 0.2 * s + 0.19 * c, yaw])  # on the left
        stance = np.array([x, y, yaw, c, s])
        out.append(placeable_steps(stance, cx, cy, cyaw, np.cos(cyaw), np.sin(cyaw), lift,
                                   line, z_line, checks, maps, m.packed_shapes))  # fmt: skip
    return out


def test_fast_paths_change_nothing_and_are_used() -> None:
    """Without the frame raster the placements are the same; with a frame raster that calls
    every cell clear, or a bound that calls every pair of soles apart, they change."""
    m = ObstacleMap(load_scene(SCENES / "step_over_two_bars.toml").obstacles)
    checks, maps = m.step_checks((0.04, 0.04), 0.38)
    fast = _placements(m, maps, checks, 3)
    off = _placements(m, (*maps[:5], np.zeros(0, dtype=bool)), checks, 3)
    lying = _placements(m, (*maps[:5], np.zeros_like(maps[5])), checks, 3)
    loose = checks.copy()
    loose[7] = -10.0
    apart = _placements(m, maps, loose, 3)
    pairs = zip(fast, off, strict=True)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in pairs)
    assert any(a[1].any() for a in fast)  # some swings meet obstacles
    assert any(a[1].sum() != b[1].sum() for a, b in zip(fast, lying, strict=True))
    assert any(len(a[0]) != len(b[0]) for a, b in zip(fast, apart, strict=True))
