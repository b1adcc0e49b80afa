"""What the joint controllers add to the ideal joint angles so that the servos follow them.

A MuJoCo position servo drives its joint with tau = kp (u - q) - kv qd, where u is the
target after the first-order motor dynamics (time constant T). Holding the target exactly
needs u = q_d + (kv / kp) qd_d + tau_d / kp, where tau_d is the torque the joint must
deliver: without it the joint lags by tau_d / kp. Two terms, as a joint controller with
velocity and torque feed-forward has them:

* velocity: qd_d (kv / kp + T) for every joint (the damping and the motor's lag);
* torque: tau_d / kp for the joints whose subtree moves freely, the swing leg (hip to toe),
  the arms and the head. tau_d is the inverse dynamics of the ideal model (pinocchio's
  RNEA, rotor inertia included: the MJCF's armature) at its q, qd and qdd with the base
  held unaccelerated; a joint's torque is the dynamics of its subtree, so for these joints
  it does not depend on how the base or the other leg move. The stance leg and the pelvis
  joints carry the robot on the ground: their torques come from the contact forces, which
  a kinematic model does not know, so they get no torque term (their deviation is the
  stabiliser's business).

Why the torque term: the hip of a swinging leg has about 3.7 times the rotor's inertia in
its links (joint-space inertia 2.96 kg m^2 against the armature's 0.8), so the servo's
12 Hz design is about 6 Hz for the leg and it lags by M qdd / kp. After a 0.65 m step-over
step the lead foot touched down 4.5 cm short of the ideal model's and still sliding at
0.16-0.30 m/s; the next step, anchored on it, then ran 3 cm nearer the obstacle than its
prediction (`sim.step_execution.touch_down`).

qdd is the ideal model's own acceleration: the change of its qd over one control period.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

SIDES = ("left", "right")  # index = TaskReference.swing
LEG_JOINT_KEYS = ("hip", "knee", "ankle", "toe")
FREE_JOINT_KEYS = ("shoulder", "elbow", "head")


def _joint_indices(model: pin.Model, keep) -> np.ndarray:
    """Actuated-joint indices (0-based after the floating base) of the 1-DoF joints whose
    name satisfies `keep`."""
    out = []
    for j in range(2, model.njoints):  # 0: universe, 1: floating base
        if model.joints[j].nv == 1 and keep(model.names[j]):
            out.append(model.joints[j].idx_v - 6)
    return np.array(sorted(out), dtype=int)


class ServoFeedforward:
    """Servo targets (24,) from the ideal model's q, qd (and qdd from successive qd).

    Args:
        model: the pinocchio model of the ideal robot (floating base first).
        mj_model: the MuJoCo model whose position actuators (kp, kv, T) run the joints, in
            the same joint order.
        dt_s: the control period [s] (qdd is the change of qd over it).
        torque: add the torque term (False: velocity feed-forward only).
    """

    def __init__(
        self, model: pin.Model, mj_model: mujoco.MjModel, dt_s: float, torque: bool = True
    ) -> None:
        kp = mj_model.actuator_gainprm[:, 0]
        kv = -mj_model.actuator_biasprm[:, 2]
        tau_m = mj_model.actuator_dynprm[:, 0]
        self.velocity_gain_s = kv / kp + tau_m  # (24,)
        self.inverse_kp = 1.0 / kp  # (24,) [rad/Nm]
        self.torque = bool(torque)
        self.dt_s = float(dt_s)
        self._model = model
        self._data = model.createData()
        self.free_joints = _joint_indices(model, lambda n: any(k in n for k in FREE_JOINT_KEYS))
        self.leg_joints = tuple(
            _joint_indices(
                model, lambda n, s=side: n.startswith(s) and any(k in n for k in LEG_JOINT_KEYS)
            )
            for side in SIDES
        )
        # per swing (-1 none, 0 left, 1 right): 1 on the joints that get the torque term
        self._masks = {-1: np.zeros(mj_model.nu)}
        self._masks[-1][self.free_joints] = 1.0
        for k, leg in enumerate(self.leg_joints):
            self._masks[k] = self._masks[-1].copy()
            self._masks[k][leg] = 1.0
        self._offset_rad = np.zeros(mj_model.nu)
        self._v_prev = np.zeros(model.nv)
        self._a = np.zeros(model.nv)
        self._started = False
        self.torque_nm = np.zeros(mj_model.nu)  # the last torque term's tau_d (0 where none)
        self.ctrl = np.zeros(mj_model.nu)

    def targets(self, q: np.ndarray, v: np.ndarray, swing: int) -> np.ndarray:
        """Position targets (24,) [rad] for ideal q (nq,), qd v (nv,) and the swing foot
        (0 left, 1 right, -1 none). Returns an internal buffer, overwritten by the next call."""
        np.multiply(v[6:], self.velocity_gain_s, out=self.ctrl)
        self.ctrl += q[7:]
        if not self.torque:
            return self.ctrl
        if self._started:
            np.subtract(v, self._v_prev, out=self._a)
            self._a /= self.dt_s
        self._started = True
        self._v_prev[:] = v
        self._a[:6] = 0.0  # the base held unaccelerated: only subtree torques are used
        tau = pin.rnea(self._model, self._data, q, v, self._a)
        np.multiply(tau[6:], self._masks[swing], out=self.torque_nm)
        np.multiply(self.torque_nm, self.inverse_kp, out=self._offset_rad)
        self.ctrl += self._offset_rad
        return self.ctrl
