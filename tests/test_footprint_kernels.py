"""The compiled foothold and swing checks (planner.footprint_kernels) against a brute force:
every sole against every shape by the exact rectangle-polygon distance, no raster, no
bounding boxes, no shortcuts. 10^4 random soles per scene, fixed seeds, crowded around the
obstacles so that hits, misses and near misses all occur."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from planner.foothold_validity import FOOTHOLD_COLUMN_HEIGHT_M, LOWER_LEG_HEIGHT_M, ObstacleMap
from planner.sole_geometry import (
    SOLE_CENTRE_FORWARD_M,
    SOLE_HALF_LENGTH_M,
    SOLE_HALF_WIDTH_M,
    rectangles_shape_distance,
)
from scenes import footprint as fp
from scenes import load_scene

SCENES = pathlib.Path(__file__).resolve().parents[1] / "scenes"
N_SOLES = 10_000


def _soles(m: ObstacleMap, seed: int) -> tuple[np.ndarray, ...]:
    """Random sole frames (x, y, yaw) and swing heights z, each (N_SOLES,): uniform over the
    obstacles' bounding box grown by 0.3 m."""
    rng = np.random.default_rng(seed)
    bbox = m.packed_shapes.bbox
    lo, hi = bbox[:, :2].min(axis=0) - 0.3, bbox[:, 2:].max(axis=0) + 0.3
    x = rng.uniform(lo[0], hi[0], N_SOLES)
    y = rng.uniform(lo[1], hi[1], N_SOLES)
    yaw = rng.uniform(-np.pi, np.pi, N_SOLES)
    z = rng.uniform(-0.05, 0.4, N_SOLES)
    return x, y, yaw, z


def _brute_force(m: ObstacleMap, x, y, yaw, margin, z=None) -> np.ndarray:
    """(n, m) bool by the exact distance of every sole to every shape."""
    cx = x + SOLE_CENTRE_FORWARD_M * np.cos(yaw)
    cy = y + SOLE_CENTRE_FORWARD_M * np.sin(yaw)
    out = np.zeros((len(x), len(m.shapes)), dtype=bool)
    for j, shape in enumerate(m.shapes):
        d = rectangles_shape_distance(cx, cy, yaw, SOLE_HALF_LENGTH_M, SOLE_HALF_WIDTH_M, shape)
        hit = d < shape.radius + margin
        if z is None:
            hit &= shape.z_low < FOOTHOLD_COLUMN_HEIGHT_M
        else:
            tol = fp.TOLERANCE_M
            hit &= (shape.z_high > z + tol) & (shape.z_low < z + LOWER_LEG_HEIGHT_M - tol)
        out[:, j] = hit
    return out


@pytest.mark.parametrize(
    "scene",
    ["clutter", "paper_experiment", "slalom", "step_over_two_bars", "walled_in_goal"],
)
def test_kernel_equals_the_brute_force(scene: str) -> None:
    m = ObstacleMap(load_scene(SCENES / f"{scene}.toml").obstacles)
    x, y, yaw, z = _soles(m, seed=len(scene))
    feet = m.foothold_collisions(x, y, yaw)
    swing = m.swing_collisions(x, y, yaw, z)
    assert np.array_equal(feet, _brute_force(m, x, y, yaw, m.sole_margin_m))
    assert np.array_equal(swing, _brute_force(m, x, y, yaw, m.swing_margin_m, z))
    # the soles cover hits and misses of both checks
    assert 0.05 < feet.any(axis=1).mean() < 0.95
    assert 0.05 < swing.any(axis=1).mean() < 0.95


def test_kernel_handles_points_segments_and_no_obstacles() -> None:
    """Every shape kind (a post: a point with a radius; a capsule: a segment; boxes and a
    mesh: polygons) is among the scenes above; here also a map with no obstacle."""
    m = ObstacleMap(load_scene(SCENES / "clutter.toml").obstacles)
    kinds = {int(k) for k in m.packed_shapes.n_verts}
    assert {1, 2}.issubset(kinds) and max(kinds) > 2, kinds
    empty = ObstacleMap((), region=(-1.0, -1.0, 1.0, 1.0))
    assert empty.foothold_collisions([0.0, 0.3], [0.0, 0.1], [0.0, 1.0]).shape == (2, 0)


@pytest.mark.parametrize("scene", ["clutter", "paper_experiment", "slalom"])
@pytest.mark.parametrize("escaping", [False, True])
def test_placeable_steps_equal_the_numpy_checks(scene: str, escaping: bool) -> None:
    """The compiled placement and nominal-swing test of the A* expansion equals the
    composition of the planner's numpy checks (upper body, soles apart, free floor, swing
    apart, swing collisions) on random stances and the planner's own actions."""
    from planner.astar_footsteps import AStarConfig, AStarFootsteps
    from planner.astar_swing import swing_clears_stance, swing_hits, upper_body_clear
    from planner.foothold_validity import FOOT_GAP_M, SWING_FOOT_GAP_M, UPPER_BODY_RADIUS_M
    from planner.footstep_plan import Foothold, FootstepLimits
    from planner.swing_parameters import NOMINAL_DZ_M

    obstacles = load_scene(SCENES / f"{scene}.toml").obstacles
    planner = AStarFootsteps(obstacles, FootstepLimits(), AStarConfig(deterministic=True))
    m = ObstacleMap(obstacles)
    samples = planner.swing_samples
    rng = np.random.default_rng(11 + escaping)
    bbox = m.packed_shapes.bbox
    lo, hi = bbox[:, :2].min(axis=0) - 0.5, bbox[:, 2:].max(axis=0) + 0.5
    acts = planner.actions
    placed = 0
    for _ in range(60):
        x, y = rng.uniform(lo, hi)
        yaw = rng.uniform(-np.pi, np.pi)
        side = rng.choice([-1.0, 1.0])
        lift = Foothold("left", x + rng.normal(0, 0.2), y + side * 0.19, 0.0, yaw + rng.normal())
        c, s = np.cos(yaw), np.sin(yaw)
        fwd, lat, turn = acts[:, 0], side * acts[:, 1], side * acts[:, 2]
        cx, cy, cyaw = x + c * fwd - s * lat, y + s * fwd + c * lat, yaw + turn
        need = UPPER_BODY_RADIUS_M
        escape = None
        if escaping:
            escape = (lift.x, lift.y)
            m0x, m0y = 0.5 * (x + lift.x), 0.5 * (y + lift.y)
            now = m.upper_body_distance(
                np.array([m0x, 0.5 * (m0x + x)]), np.array([m0y, 0.5 * (m0y + y)])
            )
            need = min(need, float(now.min()))
        idx, hits = m.placeable_steps(
            (x, y, yaw), cx, cy, cyaw, np.cos(cyaw), np.sin(cyaw), (lift.x, lift.y, lift.yaw),
            samples.line, samples.vertical * NOMINAL_DZ_M, (FOOT_GAP_M, SWING_FOOT_GAP_M), need,
        )  # fmt: skip
        stance = (x, y, yaw)
        keep = upper_body_clear(m, x, y, cx, cy, escape)
        keep &= soles_apart_ref(cx, cy, cyaw, stance)
        keep &= m.footholds_free(cx, cy, cyaw)
        keep &= swing_clears_stance(samples.line, lift, cx, cy, cyaw, stance)
        ref = np.flatnonzero(keep)
        assert np.array_equal(idx, ref)
        if len(ref) == 0:
            assert hits.shape == (0, len(m.shapes))
            continue
        ex, ey = cx[ref] - lift.x, cy[ref] - lift.y
        dyaw = (cyaw[ref] - lift.yaw + np.pi) % (2.0 * np.pi) - np.pi
        nominal = np.full(len(ref), NOMINAL_DZ_M)
        ref_hits = swing_hits(
            m, samples, lift.x, lift.y, lift.yaw, ex, ey, dyaw, nominal, np.zeros(len(ref))
        )
        assert np.array_equal(hits, ref_hits)
        placed += len(ref)
    assert placed > 100  # the stances were not all shut in


def soles_apart_ref(cx, cy, cyaw, stance) -> np.ndarray:
    from planner.foothold_validity import FOOT_GAP_M, soles_apart

    return soles_apart(cx, cy, cyaw, stance, FOOT_GAP_M)
