"""Test helper: the ideal robot standing in `home` and its footholds."""

from __future__ import annotations

import math

from planner.footstep_plan import Foothold
from robot.kinematics import mj_to_pin_q
from robot.model import home_qpos


def home_footholds(law) -> tuple:
    """(q0, {"left": Foothold, "right": Foothold}) of `home`, after `law.kinematics(q0)`."""
    q0 = mj_to_pin_q(home_qpos())
    law.kinematics(q0)
    feet = {}
    for k, foot in enumerate(("left", "right")):
        M = law.data.oMf[law.sole_frames[k]]
        feet[foot] = Foothold(foot, *M.translation, math.atan2(M.rotation[1, 0], M.rotation[0, 0]))
    return q0, feet
