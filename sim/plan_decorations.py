"""The goal and the planned footsteps drawn into a rendered picture, and nowhere else.

After `mujoco.Renderer.update_scene` has filled its `mujoco.MjvScene` from the model and the
data, :func:`draw_decorations` appends geoms to that scene's list (`mujoco.mjv_initGeom`,
`ngeom += 1`, never past `maxgeom`). They exist only in the picture: the model gets no body,
geom or contact, so the physics and every result stay as they are.

- The goal: a flat disc on the floor at the goal's (x, y) and an arrow along its yaw.
- A planned foothold: a thin plate of the sole's outline (`robot.model.SOLE_BACK_M` behind
  the sole frame to `SOLE_FRONT_M` ahead, `SOLE_HALF_WIDTH_M` to each side) on the floor at
  its pose, left blue and right green as in the recording; a step over (the swing that
  lands there passes over an obstacle) with an orange rim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from planner.footstep_plan import Foothold
from robot.model import SOLE_BACK_M, SOLE_FRONT_M, SOLE_HALF_WIDTH_M
from scenes import Pose2D
from sim.recording_style import LEFT_RGB, RIGHT_RGB, STEP_OVER_RGB

#: Plates and discs lie this far above the floor (the floor would hide them otherwise) [m].
DECORATION_LIFT_M = 0.003
PLATE_HALF_THICKNESS_M = 0.002
STEP_OVER_RIM_M = 0.012  # the orange rim's width around a step-over foothold [m]
GOAL_RADIUS_M = 0.2
GOAL_ARROW_LENGTH_M = 0.5
GOAL_ARROW_WIDTH_M = 0.025
GOAL_RGBA = (0.9, 0.15, 0.45, 0.85)
FOOT_ALPHA = 0.8
FOOT_RGBA = {
    "left": (*(c / 255 for c in LEFT_RGB), FOOT_ALPHA),
    "right": (*(c / 255 for c in RIGHT_RGB), FOOT_ALPHA),
}
STEP_OVER_RGBA = (*(c / 255 for c in STEP_OVER_RGB), 1.0)
_IDENTITY = np.eye(3).reshape(-1)


@dataclass(frozen=True)
class PlanDecorations:
    """What to draw: the `goal` (None: none) on the surface `goal_z_m` [m] high under it
    (`scenes.surfaces`), and the planned `footholds` in order."""

    goal: Pose2D | None = None
    footholds: tuple[Foothold, ...] = ()
    goal_z_m: float = 0.0

    def points_m(self) -> np.ndarray:
        """The goal's and the footholds' positions, world (n, 3) [m] (the free camera
        frames them with the robot and the obstacles)."""
        pts = [(f.x, f.y, f.z) for f in self.footholds]
        if self.goal is not None:
            pts.append((self.goal.x, self.goal.y, self.goal_z_m))
        return np.array(pts, dtype=float).reshape(-1, 3)


def draw_decorations(scene: mujoco.MjvScene, decorations: PlanDecorations) -> int:
    """Append the decorations' geoms to `scene` (after `update_scene`); returns how many were
    drawn (fewer than asked when the scene's `maxgeom` is reached)."""
    n0 = scene.ngeom
    for f in decorations.footholds:
        _draw_foothold(scene, f)
    if decorations.goal is not None:
        _draw_goal(scene, decorations.goal, decorations.goal_z_m)
    return scene.ngeom - n0


def _next_geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    """The scene's next free geom, counted as drawn; None when `maxgeom` is reached."""
    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return geom


def _draw_geom(scene, kind, size, pos, mat, rgba) -> None:
    """One decoration geom (`size`, `pos` (3,) [m], row-major `mat` (9,), `rgba` in 0..1)."""
    geom = _next_geom(scene)
    if geom is None:
        return
    mujoco.mjv_initGeom(geom, kind, size, pos, mat, np.asarray(rgba, dtype=np.float32))
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def _draw_arrow(scene, tail_m: np.ndarray, tip_m: np.ndarray, width_m: float, rgba) -> None:
    """An arrow from `tail_m` to `tip_m` (world (3,) [m]), `width_m` thick."""
    geom = _next_geom(scene)
    if geom is None:
        return
    arrow = mujoco.mjtGeom.mjGEOM_ARROW
    mujoco.mjv_initGeom(geom, arrow, np.zeros(3), np.zeros(3), _IDENTITY,
                        np.asarray(rgba, dtype=np.float32))  # fmt: skip
    mujoco.mjv_connector(geom, arrow, width_m, tail_m, tip_m)
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def _yaw_mat(yaw_rad: float) -> np.ndarray:
    """Rotation about z by `yaw_rad`, row-major (9,)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0])


def _draw_foothold(scene: mujoco.MjvScene, f: Foothold) -> None:
    """The sole plate of foothold `f` (and a step over's rim under it)."""
    half_length = 0.5 * (SOLE_BACK_M + SOLE_FRONT_M)
    forward = 0.5 * (SOLE_FRONT_M - SOLE_BACK_M)  # the plate's centre ahead of the sole frame
    c, s = math.cos(f.yaw), math.sin(f.yaw)
    z = f.z + DECORATION_LIFT_M + PLATE_HALF_THICKNESS_M
    pos = np.array([f.x + c * forward, f.y + s * forward, z])
    mat = _yaw_mat(f.yaw)
    box = mujoco.mjtGeom.mjGEOM_BOX
    if f.step_over:
        rim = [half_length + STEP_OVER_RIM_M, SOLE_HALF_WIDTH_M + STEP_OVER_RIM_M]
        size = np.array([*rim, PLATE_HALF_THICKNESS_M])
        _draw_geom(scene, box, size, pos - [0.0, 0.0, 0.5 * PLATE_HALF_THICKNESS_M], mat,
                   STEP_OVER_RGBA)  # fmt: skip
    size = np.array([half_length, SOLE_HALF_WIDTH_M, PLATE_HALF_THICKNESS_M])
    _draw_geom(scene, box, size, pos, mat, FOOT_RGBA[f.foot])


def _draw_goal(scene: mujoco.MjvScene, goal: Pose2D, surface_z_m: float) -> None:
    """The goal's disc on the surface `surface_z_m` [m] high and its yaw arrow."""
    z = surface_z_m + DECORATION_LIFT_M + PLATE_HALF_THICKNESS_M
    centre = np.array([goal.x, goal.y, z])
    size = np.array([GOAL_RADIUS_M, PLATE_HALF_THICKNESS_M, 0.0])
    _draw_geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, size, centre, _IDENTITY, GOAL_RGBA)
    tail = centre + [0.0, 0.0, GOAL_ARROW_WIDTH_M]  # the arrow's shaft fully above the floor
    tip = tail + GOAL_ARROW_LENGTH_M * np.array([math.cos(goal.yaw), math.sin(goal.yaw), 0.0])
    _draw_arrow(scene, tail, tip, GOAL_ARROW_WIDTH_M, (*GOAL_RGBA[:3], 1.0))
