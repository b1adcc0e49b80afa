"""The three-mass model's numbers, taken from the robot model (never typed in by hand)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from planner.walking_pattern import MassModel
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import home_qpos

#: The bodies of one leg that the three-mass model moves rigidly with the foot. The thigh
#: pivots about the hip and moves far less than the foot, so it is counted with the trunk
#: (as are the hip links): with the thigh in the leg mass the planned ZMP of the kinematic
#: walking rollout missed the multibody ZMP by 3.9 cm RMS (13 cm at the 99th percentile),
#: with the lower leg only by 2.0 cm (3.7 cm); a single mass: 6.3 cm (18 cm).
LEG_BODIES = ("shank", "ankle_link", "foot", "toe")


def mass_model_from_robot(pin_model: pin.Model | None = None, side: str = "left") -> MassModel:
    """Masses and the leg mass point (in the sole frame, at `home`) of the three-mass model."""
    model = pin_model if pin_model is not None else load_pin_model()
    data = model.createData()
    q = mj_to_pin_q(home_qpos())
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    m_leg, first_moment = 0.0, np.zeros(3)
    for body in LEG_BODIES:
        fid = model.getFrameId(f"{side}_{body}", pin.BODY)
        joint = model.frames[fid].parentJoint
        inertia = model.inertias[joint]
        # every leg body sits on its own joint: the joint's inertia is the body's
        m_leg += inertia.mass
        first_moment += inertia.mass * (data.oMi[joint].act(inertia.lever))
    leg_com_world = first_moment / m_leg
    sole = data.oMf[model.getFrameId(f"{side}_sole")]
    leg_point = sole.actInv(leg_com_world)
    total = pin.computeTotalMass(model)
    return MassModel(float(total - 2 * m_leg), float(m_leg), tuple(float(v) for v in leg_point))
