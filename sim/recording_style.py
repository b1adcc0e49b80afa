"""The recording's timelines, colours and line widths, shared by its parts.

Colours are RGB (0-255); radii and lengths are in metres (see `sim.recording` for the layout).
"""

from __future__ import annotations

from sim.scene_builder import OBSTACLE_RGBA, WALKABLE_RGBA

APPLICATION_ID = "lola"
#: Timeline of everything that happens in the episode: a duration in simulated seconds.
SIM_TIME = "sim_time"
#: Timeline of the per-step data: a sequence, the index of the walking step.
STEP = "step"

FOOTSTEP_LIFT_M = 0.002  # drawn this far above the foothold so the floor does not hide it
FLOOR_SPACING_M = 0.5
FLOOR_MARGIN_M = 1.0
FORCE_SCALE_M_PER_N = 0.001

LEFT_RGB = (40, 110, 255)
RIGHT_RGB = (40, 200, 80)
STEP_OVER_RGB = (255, 150, 0)
OBSTACLE_RGB = tuple(round(255 * c) for c in OBSTACLE_RGBA[:3])
WALKABLE_RGB = tuple(round(255 * c) for c in WALKABLE_RGBA[:3])
ROBOT_RGB = (175, 180, 190)
ROBOT_LEFT_RGB = (150, 175, 235)
ROBOT_RIGHT_RGB = (150, 215, 160)
FLOOR_RGB = (95, 100, 105)
COM_PLAN_RGB = (230, 60, 220)
COM_EXECUTED_RGB = (250, 215, 40)
COM_PREDICTED_RGB = (200, 120, 255)
FOOT_PREDICTED_RGB = (255, 170, 60)
COP_PLAN_RGB = (235, 50, 50)
LEFT_PLAN_RGB = (130, 170, 255)
RIGHT_PLAN_RGB = (130, 230, 150)
COLLISION_RGB = (255, 0, 0)
#: A closest pair's line: this colour at contact, fading to DISTANCE_FAR_RGB at activation.
DISTANCE_NEAR_RGB = (230, 40, 40)
DISTANCE_FAR_RGB = (40, 200, 80)
AXIS_MEAS_RGB = {"x": (220, 50, 50), "y": (40, 170, 60), "z": (50, 100, 230)}
AXIS_REF_RGB = {"x": (245, 165, 165), "y": (160, 225, 165), "z": (165, 190, 245)}

STRIP_RADIUS_M = 0.004
FOOTSTEP_RADIUS_M = 0.004
STEP_OVER_RADIUS_M = 0.008
FLOOR_RADIUS_M = 0.0015
ARROW_RADIUS_M = 0.008
DISTANCE_RADIUS_M = 0.003
COLLISION_POINT_RADIUS_M = 0.015
