"""`lola show`'s picture: the plan drawn in, and the head camera seeing the ground ahead."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from planner.footstep_plan import goal_reached
from scenes import load_scene, resolve_scene
from sim.render import SceneRenderer
from sim.scene_builder import compile_scene, reset
from sim.scene_picture import scene_picture

W, H = 320, 240


def orange(image: np.ndarray) -> np.ndarray:
    """The obstacles' pixels (OBSTACLE_RGBA, lit or in shade)."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return (r > 150) & (r - g > 50) & (g - b > 40)


def foothold_pixels(image: np.ndarray) -> np.ndarray:
    """The planned footholds' pixels: left blue or right green (the recording's colours)."""
    r, g, b = (image[..., k].astype(int) for k in range(3))
    blue = (b > 170) & (r < 110) & (b - g > 60)
    green = (g > 150) & (r < 110) & (g - b > 60)
    return blue | green


def test_the_head_camera_sees_the_low_bar_ahead():
    scene = load_scene(resolve_scene("step_over_high_bar"))  # a 0.15 m bar 1.5 m ahead
    with_bar = scene_picture(compile_scene(scene), "head_camera", W, H, plan=False)
    no_bar = replace(scene, obstacles=())
    without = scene_picture(compile_scene(no_bar), "head_camera", W, H, plan=False)
    assert with_bar.head_tilt_rad == without.head_tilt_rad < np.radians(-30)
    assert orange(with_bar.image).mean() > 0.05
    assert not orange(without.image).any()
    # the head held where `home` has it looks over the bar
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    renderer = SceneRenderer(sm.model, W, H)
    level = renderer.render(data, camera="head_camera")
    renderer.close()
    assert not orange(level).any()


def test_the_plan_reaches_the_goal_and_is_drawn():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    planned = scene_picture(sm, "free", W, H)
    plain = scene_picture(sm, "free", W, H, plan=False)
    a, b = planned.plan.footholds[-2:]
    assert goal_reached(a, b, sm.scene.goal)
    assert plain.plan is None and plain.plan_time_s == 0.0
    assert foothold_pixels(planned.image).sum() > 200
    assert not foothold_pixels(plain.image).any()
