"""`lola show`'s picture: a scene at its start with the goal, the footstep plan and the head
looking ahead.

The robot stands in `home` at the start pose (`sim.scene_builder.reset`). Unless asked not
to, the footstep planner an episode would use (`sim.episode_setup.footstep_planner`: the
scene's explicit footsteps, A* among its obstacles, or free-space footsteps) plans from
there to the goal, as the episode's first plan does but without its horizon's cut (up to
`MAX_SHOWN_STEPS`); its footholds and the goal are drawn into the picture only
(`sim.plan_decorations`). The head is posed where the episode's gaze law (`sim.head_gaze`)
settles before the first step: looking at the ground `look_ahead_m` ahead on that plan
(without a plan: on the straight line to the goal), so the head camera shows what the robot
sees as it sets off. The model is not changed: the pose is the picture's state only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from planner.footstep_plan import FootstepPlan, other_foot
from scenes.surfaces import goal_height_m
from sim.commands import CommandQueue
from sim.episode_setup import first_swing_foot, footstep_planner
from sim.head_gaze import (
    PAN_Q,
    TILT_Q,
    HeadGaze,
    HeadGazeConfig,
    gaze_angles,
    path_points_m,
    point_along,
)
from sim.plan_decorations import PlanDecorations
from sim.render import SceneRenderer
from sim.scene_builder import SceneModel, reset
from sim.summary import sole_footholds

#: The most footholds a shown plan has (a plan to a far goal is cut there).
MAX_SHOWN_STEPS = 200


@dataclass
class ScenePicture:
    """A rendered picture and what was drawn in it."""

    image: np.ndarray  # (h, w, 3) uint8
    plan: FootstepPlan | None  # None: not planned
    plan_time_s: float  # wall time of the planning [s] (0 without a plan)
    head_pan_rad: float
    head_tilt_rad: float


def first_plan(sm: SceneModel, data: mujoco.MjData) -> FootstepPlan:
    """The scene's footstep plan from where the robot stands in `data` to its goal."""
    scene = sm.scene
    feet = sole_footholds(data)
    goal = CommandQueue(scene).first_goal() or scene.goal  # a command at t = 0, as an episode
    swing = first_swing_foot(scene, goal)
    planner = footstep_planner(scene)
    return planner.plan(feet[other_foot(swing)], feet[swing], goal, MAX_SHOWN_STEPS)


def pose_head(
    sm: SceneModel, data: mujoco.MjData, footholds, config: HeadGazeConfig | None = None
) -> tuple[float, float]:
    """Turn the head in `data` (then `mj_forward`) to look at the ground `look_ahead_m` ahead
    along `footholds` to the goal (`config`: the gaze law's, default `HeadGazeConfig()`);
    returns (pan, tilt) [rad]."""
    config = HeadGazeConfig() if config is None else config
    gaze = HeadGaze(config)
    goal = sm.scene.goal
    path = path_points_m(sole_footholds(data), footholds, goal)
    target = point_along(path, config.look_ahead_m, goal.yaw)
    head = sm.robot_id(mujoco.mjtObj.mjOBJ_BODY, "head")  # its origin is the tilt joint's
    torso = data.xmat[sm.robot_id(mujoco.mjtObj.mjOBJ_BODY, "torso")]
    yaw = math.atan2(torso[3], torso[0])
    angles = gaze.clamp(*gaze_angles(data.xpos[head], yaw, target, gaze.geometry.camera_up_m))
    data.qpos[[PAN_Q, TILT_Q]] = angles
    mujoco.mj_forward(sm.model, data)
    return angles


def scene_picture(
    sm: SceneModel, camera: str, width: int, height: int, plan: bool = True
) -> ScenePicture:
    """The scene at its start seen from `camera` (module docstring); `plan`: plan and draw
    the footsteps (False: the goal only, and the head looks along the line to it).

    Raises SimulationError for an unknown camera (before any planning)."""
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    renderer = SceneRenderer(sm.model, width=width, height=height)
    try:
        renderer.check_camera(camera)
        t0 = time.perf_counter()
        footsteps = first_plan(sm, data) if plan else None
        plan_time_s = time.perf_counter() - t0 if plan else 0.0
        footholds = () if footsteps is None else tuple(footsteps.footholds)
        pan, tilt = pose_head(sm, data, footholds)
        decorations = PlanDecorations(sm.scene.goal, footholds, goal_height_m(sm.scene))
        image = renderer.render(data, camera=camera, decorations=decorations)
    finally:
        renderer.close()
    return ScenePicture(image, footsteps, plan_time_s, pan, tilt)

