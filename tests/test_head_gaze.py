"""The head's gaze: its geometry against MuJoCo's camera, its path, its lag and limits, and
where the head camera looks while the robot walks."""

from __future__ import annotations

import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

import sim.episode as episode
from planner.footstep_plan import Foothold
from scenes import Pose2D, load_scene, resolve_scene
from sim.episode import EpisodeOptions, run_episode
from sim.head_gaze import (
    PAN_Q,
    TILT_Q,
    HeadGaze,
    HeadGazeConfig,
    HeadGeometry,
    gaze_angles,
    path_points_m,
    point_along,
)
from sim.scene_builder import compile_scene, reset

#: Where the head camera's optical axis meets the floor while walking, horizontally from
#: the camera [m]: the gaze point lies `look_ahead_m` (2 m) ahead of the feet's midpoint.
HIT_RANGE_M = (1.6, 2.4)


def optical_axis(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """The head camera's position and viewing direction (world)."""
    cam = data.cam("lola/head_camera")
    return cam.xpos.copy(), -cam.xmat.reshape(3, 3)[:, 2]


def floor_hit(data: mujoco.MjData) -> np.ndarray | None:
    """Where the optical axis meets the floor (z = 0), None if it does not."""
    p, d = optical_axis(data)
    return None if d[2] >= 0 else p - (p[2] / d[2]) * d


def test_the_angles_put_the_optical_axis_through_the_target():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    head = data.body("lola/head")
    torso = data.body("lola/torso").xmat
    yaw = math.atan2(torso[3], torso[0])
    up = HeadGeometry.from_model().camera_up_m
    rng = np.random.default_rng(3)
    for _ in range(20):
        target = np.array([rng.uniform(1.0, 4.0), rng.uniform(-1.5, 1.5), 0.0])
        data.qpos[[PAN_Q, TILT_Q]] = gaze_angles(head.xpos.copy(), yaw, target, up)
        mujoco.mj_forward(sm.model, data)
        p, d = optical_axis(data)
        miss = np.linalg.norm(np.cross(target - p, d))  # the target's distance from the axis
        assert miss < 0.02, (target, miss)  # the upper body stands within 0.5 deg of upright


def test_the_geometry_is_read_from_the_model():
    g = HeadGeometry.from_model()
    assert g.pivot_height_m == pytest.approx(0.58) and g.camera_up_m == pytest.approx(0.10)


def test_the_path_runs_through_the_feet_midpoints_to_the_goal_and_on():
    feet = {"left": Foothold("left", 0.0, 0.1, 0.0, 0.0), "right": Foothold("right", 0, -0.1, 0, 0)}
    steps = [Foothold("left", 0.3, 0.1, 0.0, 0.0), Foothold("right", 0.6, -0.1, 0.0, 0.0)]
    pts = path_points_m(feet, steps, Pose2D(1.0, 1.0, math.pi / 2))
    np.testing.assert_allclose(pts[:, :2], [[0, 0], [0.15, 0], [0.45, 0], [1.0, 1.0]], atol=1e-12)
    np.testing.assert_allclose(point_along(pts, 0.3, 0.0), [0.3, 0.0, 0.0], atol=1e-12)
    beyond = point_along(pts, 0.45 + math.hypot(0.55, 1.0) + 0.5, math.pi / 2)
    np.testing.assert_allclose(beyond, [1.0, 1.5, 0.0], atol=1e-12)


def test_the_head_follows_with_a_limited_rate_inside_its_range():
    config = HeadGazeConfig()
    gaze = HeadGaze(config, dt_s=0.0015)
    feet = {"left": Foothold("left", 0.0, 0.1, 0.0, 0.0), "right": Foothold("right", 0, -0.1, 0, 0)}
    pattern = SimpleNamespace(state=SimpleNamespace(feet=feet), steps=(), t_start_s=0.0,
                              t_end_s=1.0)  # fmt: skip
    gaze.aim(pattern, Pose2D(0.0, 0.0, math.radians(150)))  # far to the left and behind
    q = np.zeros(31)
    q[2], q[6] = 0.95, 1.0  # upright at the height the robot walks at
    before = q.copy()
    for k in range(2000):
        gaze.point(q, 0.0015 * k)
        assert np.abs(q[[PAN_Q, TILT_Q]] - before[[PAN_Q, TILT_Q]]).max() <= (
            config.max_rate_rad_s * 0.0015 + 1e-12
        )
        before[:] = q
    assert q[PAN_Q] == pytest.approx(config.pan_limit_rad, abs=1e-4)  # clamped
    assert config.tilt_min_rad <= q[TILT_Q] < math.radians(-10)
    assert (q[:PAN_Q] == np.r_[0, 0, 0.95, 0, 0, 0, 1.0, np.zeros(PAN_Q - 7)]).all()


@pytest.mark.episode
def test_while_walking_the_head_camera_looks_at_the_ground_ahead(tmp_path, monkeypatch):
    hits = []
    run_ticks = episode.run_ticks

    def probe(setup, trace, ends, plan, pattern, commands_pending):
        shift = run_ticks(setup, trace, ends, plan, pattern, commands_pending)
        data = setup.data
        torso = data.body("lola/torso")
        heading = torso.xmat.reshape(3, 3)[:2, 0]
        hit = floor_hit(data)
        hits.append((data.time, hit, optical_axis(data)[0], heading / np.linalg.norm(heading)))
        return shift

    monkeypatch.setattr(episode, "run_ticks", probe)
    options = EpisodeOptions(
        out_dir=tmp_path, progress=False, record=False, optimizer=None, time_limit_s=4.0
    )
    result = run_episode(load_scene(resolve_scene("flat")), options)
    assert len(hits) >= 4
    for t, hit, camera, heading in hits[1:]:  # after the first step the head has settled
        assert hit is not None, f"at {t:.2f} s the camera looks above the horizon"
        ahead = hit[:2] - camera[:2]
        assert HIT_RANGE_M[0] < float(ahead @ heading) < HIT_RANGE_M[1], (t, ahead)
        assert abs(heading[0] * ahead[1] - heading[1] * ahead[0]) < 0.15  # on the path
    # every joint, the head's included, stayed inside its margined range
    assert result.summary["metrics"]["joint_limit_excess_deg"]["deg"] < 0
