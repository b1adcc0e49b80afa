"""The whole-body controller at 1.5 ms: eq. (10) integrated on the robot's ideal model.

As on the real robot, the controller keeps its own kinematic model state q (the ideal
configuration, floating base included) and integrates the control law with forward Euler at
the control period; the joint angles of q are the position targets of the servos. Task
drift of the integration is corrected inside the law (closed-loop term K (w_d - w(q))); what
the real (simulated) robot does differently from its ideal model is the stabiliser's
business (`sim/stabilizer.py`), which modifies the references w_d before the law sees them.

Servo feed-forward (`sim.servo_feedforward`): the joint controllers add to the ideal joint
angles what a position servo needs to hold them: qd (kv/kp + T_motor) against the damping
and the motor's lag, and for the freely moving joints (swing leg, arms, head) the ideal
model's inverse-dynamics torque over kp.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from robot.control_law import ControlLaw, TaskReference
from robot.model import CONTROL_PERIOD_S
from sim.servo_feedforward import ServoFeedforward


class WholeBodyController:
    """Integrates the control law and produces the servos' position targets."""

    def __init__(
        self,
        law: ControlLaw,
        mj_model: mujoco.MjModel,
        q0: np.ndarray,
        dt_s: float = CONTROL_PERIOD_S,
        torque_feedforward: bool = True,
    ):
        self.law = law
        self.dt_s = dt_s
        self.q = np.array(q0, dtype=float)  # pinocchio configuration of the ideal model
        self.v = np.zeros(law.model.nv)
        self.feedforward = ServoFeedforward(law.model, mj_model, dt_s, torque_feedforward)

    def re_anchor(self, yaw_rad: float, t_xy_m: np.ndarray) -> None:
        """Move the ideal model by the planar rigid motion p -> Rz(yaw) p + t.

        Called at a step boundary with the motion that takes the ideal stance foot onto the
        localised real one, so that the next step is planned where the robot really is.
        Joint angles do not change, so neither do the servo targets.
        """
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        p = self.q[:3].copy()
        self.q[0] = c * p[0] - s * p[1] + t_xy_m[0]
        self.q[1] = s * p[0] + c * p[1] + t_xy_m[1]
        quat = pin.Quaternion(self.q[6], self.q[3], self.q[4], self.q[5])
        new = pin.Quaternion(Rz @ quat.toRotationMatrix())
        self.q[3:7] = (new.x, new.y, new.z, new.w)
        # the base twist is in the base frame: unchanged

    def tick(self, ref: TaskReference) -> np.ndarray:
        """One control period: qd from eq. (10), Euler step of q, servo targets (24,)."""
        self.q = self.law.step(self.q, ref, self.dt_s)
        self.v[:] = self.law.v
        return self.feedforward.targets(self.q, self.v, ref.swing, ref.cop_m)
