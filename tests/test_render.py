"""Offscreen pictures: the sky behind the scene, and the goal and footholds drawn into the
picture only (the model, and so the physics, never sees them)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from planner.footstep_plan import Foothold
from scenes import Pose2D, load_scene, resolve_scene
from sim.plan_decorations import PlanDecorations, draw_decorations
from sim.render import SceneRenderer
from sim.scene_builder import SKY_TEXTURE, build_mjcf, compile_scene, reset

W, H = 320, 240


@pytest.fixture
def flat():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    return sm, data


def project(data: mujoco.MjData, model: mujoco.MjModel, camera: str, p_world) -> tuple[int, int]:
    """(column, row) [px] of world point `p_world` in a W x H render of a model camera."""
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    R = data.cam_xmat[cam].reshape(3, 3)  # columns: the camera's x, y, z in the world
    p = R.T @ (np.asarray(p_world, float) - data.cam_xpos[cam])
    f = 0.5 * H / math.tan(math.radians(model.cam_fovy[cam]) / 2)
    assert p[2] < 0, "the point lies behind the camera"
    return round(W / 2 + f * p[0] / -p[2]), round(H / 2 - f * p[1] / -p[2])


def test_the_sky_fills_the_top_of_the_tracking_camera(flat):
    sm, data = flat
    renderer = SceneRenderer(sm.model, W, H)
    image = renderer.render(data, camera="track").astype(int)
    renderer.close()
    top = image[: H // 5]  # the camera looks level: the upper fifth is all sky
    assert top.min() > 100, "the sky must not be black"
    assert (top[..., 2] > top[..., 0] + 20).all(), "the sky is blue towards the zenith"


def test_the_sky_is_visual_only():
    """Without the skybox texture the model steps bit for bit the same."""
    scene = load_scene(resolve_scene("flat"))
    arena = build_mjcf(scene)
    with_sky = mujoco.MjModel.from_xml_string(arena.to_xml_string(), arena.get_assets())
    arena.asset.find("texture", SKY_TEXTURE).remove()
    no_sky = mujoco.MjModel.from_xml_string(arena.to_xml_string(), arena.get_assets())
    assert with_sky.ntex == no_sky.ntex + 1
    sm = compile_scene(scene)
    trajectories = []
    for model in (with_sky, no_sky):
        data = mujoco.MjData(model)
        mujoco.mj_resetData(model, data)
        data.qpos[:] = sm.qpos_start
        data.ctrl[:] = sm.ctrl_home
        data.act[:] = sm.act_home
        for _ in range(400):
            mujoco.mj_step(model, data)
        trajectories.append(np.concatenate([data.qpos, data.qvel, data.act]))
    np.testing.assert_array_equal(trajectories[0], trajectories[1])


def test_decorations_are_drawn_and_leave_the_model_alone(flat):
    sm, data = flat
    goal_m = (2.0, 0.0, 0.0)
    foothold = Foothold("right", 1.6, -0.2, 0.0, 0.0)
    data.qpos[sm.model.joint("lola/head_tilt").qposadr] = math.radians(-40)  # look down
    mujoco.mj_forward(sm.model, data)  # the head camera sees the ground 1-5 m ahead
    ngeom, geom_xpos = sm.model.ngeom, data.geom_xpos.copy()
    renderer = SceneRenderer(sm.model, W, H)
    bare = renderer.render(data, camera="lola/head_camera").astype(int)
    decorations = PlanDecorations(Pose2D(*goal_m[:2], 0.0), (foothold,))
    drawn = renderer.render(data, camera="lola/head_camera", decorations=decorations).astype(int)
    again = renderer.render(data, camera="lola/head_camera").astype(int)
    renderer.close()
    assert sm.model.ngeom == ngeom
    np.testing.assert_array_equal(data.geom_xpos, geom_xpos)
    np.testing.assert_array_equal(again, bare)  # nothing stays behind in the scene
    for p, rgb in ((goal_m, (230, 38, 115)), ((1.65, -0.2, 0.0), (40, 200, 80))):
        u, v = project(data, sm.model, "lola/head_camera", p)
        assert 0 <= u < W and 0 <= v < H
        assert np.abs(drawn[v, u] - bare[v, u]).max() > 60
        assert np.abs(drawn[v, u] - rgb).max() < 70, (p, drawn[v, u])
    # far from both, the pictures agree
    np.testing.assert_array_equal(drawn[:, :20], bare[:, :20])


def test_decorations_stop_at_the_scenes_geom_limit(flat):
    sm, _ = flat
    scene = mujoco.MjvScene(sm.model, maxgeom=10)
    many = tuple(Foothold("left", 0.3 * k, 0.1, 0.0, 0.0) for k in range(15))
    assert draw_decorations(scene, PlanDecorations(Pose2D(4.0, 0.0, 0.0), many)) == 10
    assert scene.ngeom == scene.maxgeom == 10
