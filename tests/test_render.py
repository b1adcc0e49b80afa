"""Offscreen pictures: the sky behind the scene (visual only: the physics never sees it)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenes import load_scene, resolve_scene
from sim.render import SceneRenderer
from sim.scene_builder import SKY_TEXTURE, build_mjcf, compile_scene, reset

W, H = 320, 240


@pytest.fixture
def flat():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    return sm, data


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
