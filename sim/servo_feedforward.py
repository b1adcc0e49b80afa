"""What the joint controllers add to the ideal joint angles so that the servos follow them.

A MuJoCo position servo drives its joint with tau = kp (u - q) - kv qd, where u is the
target after the first-order motor dynamics (time constant T). Holding the target exactly
needs u = q_d + (kv / kp) qd_d + tau_d / kp, where tau_d is the torque the joint must
deliver: without it the joint lags by tau_d / kp. Two terms, as a joint controller with
velocity and torque feed-forward has them:

* velocity: qd_d (kv / kp + T) for every joint (the damping and the motor's lag);
* torque: tau_d / kp for every joint, from the inverse dynamics of the ideal model
  (pinocchio's RNEA, rotor inertia included: the MJCF's armature) at its q, qd and qdd:

  - the joints whose subtree moves freely (the swing leg from hip to toe, the arms, the
    head) get their subtree's torque with the base held unaccelerated;
  - the joints that carry the robot on the ground (the stance leg or, in double support,
    both legs, and the two pelvis joints between the upper body and the legs) get the
    contact-consistent torque: with the base accelerating as the ideal model's does, the
    contact wrench f at the stance sole is what the floating base needs
    (J_c,base^T f = tau_base, 6 equations), and tau_joints = tau_rnea - J_c,joints^T f.
    In double support the two soles share the base wrench by the least weighted norm
    (weights: where the desired centre of pressure lies between the soles,
    :func:`support_shares`), which is exact for the sum and a model for the split (with the
    upper body's position as the weight the front leg was given its share as soon as it
    landed, and its servos slid the still unloaded foot 3.7 cm forward). The pelvis joints'
    torque does not depend on the split (it is the upper body's own dynamics).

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

from sim.servo_feedforward_kernel import (
    add_torque_targets,
    double_support,
    single_support,
    velocity_targets,
)
from sim.support_share import right_share

SIDES = ("left", "right")  # index = TaskReference.swing
LEG_JOINT_KEYS = ("hip", "knee", "ankle", "toe")
FREE_JOINT_KEYS = ("shoulder", "elbow", "head")
PELVIS_KEY = "pelvis"
#: Least share of the base wrench a sole in double support is given (keeps the split's
#: weighted solve well-posed when the upper body stands over one sole).
MIN_SUPPORT_SHARE = 0.02


def support_shares(cop_xy, left_xy, right_xy) -> tuple[float, float]:
    """(left, right) shares of the base wrench in double support: where the desired centre
    of pressure ``cop_xy`` projects on the segment between the soles ``left_xy`` and
    ``right_xy`` (each (2,) [m]; `sim.support_share.right_share`, 0.5 each for soles that
    coincide), each at least :data:`MIN_SUPPORT_SHARE`."""
    ax, ay = float(left_xy[0]), float(left_xy[1])
    bx, by = float(right_xy[0]) - ax, float(right_xy[1]) - ay
    if bx * bx + by * by < 1e-12:
        return 0.5, 0.5
    t = right_share(float(cop_xy[0]), float(cop_xy[1]), ax, ay, bx, by)
    t = min(max(t, MIN_SUPPORT_SHARE), 1.0 - MIN_SUPPORT_SHARE)
    return 1.0 - t, t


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
        self,
        model: pin.Model,
        mj_model: mujoco.MjModel,
        dt_s: float,
        torque: bool = True,
        support: bool = True,
    ) -> None:
        kp = mj_model.actuator_gainprm[:, 0]
        kv = -mj_model.actuator_biasprm[:, 2]
        tau_m = mj_model.actuator_dynprm[:, 0]
        self.velocity_gain_s = kv / kp + tau_m  # (24,)
        self.inverse_kp = 1.0 / kp  # (24,) [rad/Nm]
        self.torque = bool(torque)
        self.support = bool(support) and self.torque
        self.dt_s = float(dt_s)
        self._model = model
        # one pinocchio data for both inverse dynamics (each overwrites what it reads)
        self._data = model.createData()
        self.free_joints = _joint_indices(model, lambda n: any(k in n for k in FREE_JOINT_KEYS))
        self.leg_joints = tuple(
            _joint_indices(
                model, lambda n, s=side: n.startswith(s) and any(k in n for k in LEG_JOINT_KEYS)
            )
            for side in SIDES
        )
        self.pelvis_joints = _joint_indices(model, lambda n: n.startswith(PELVIS_KEY))
        self._soles = tuple(model.getFrameId(f"{side}_sole") for side in SIDES)
        # live views of the soles' positions in `_data` (valid after updateFramePlacement)
        self._sole_xy = tuple(self._data.oMf[f].translation[:2] for f in self._soles)
        self._base12 = np.zeros((12, 6))  # J_c,base of both soles, stacked
        self._w12 = np.zeros(12)  # the soles' shares, per wrench row
        # per swing (-1 none, 0 left, 1 right): 1 on the joints whose subtree moves freely
        self._masks = {-1: np.zeros(mj_model.nu)}
        self._masks[-1][self.free_joints] = 1.0
        for k, leg in enumerate(self.leg_joints):
            self._masks[k] = self._masks[-1].copy()
            self._masks[k][leg] = 1.0
        # ... and 1 on the joints that carry the robot (the contact-consistent torque)
        self.support_masks = {-1: np.zeros(mj_model.nu)}
        self.support_masks[-1][np.concatenate([self.pelvis_joints, *self.leg_joints])] = 1.0
        for k in (0, 1):
            self.support_masks[k] = np.zeros(mj_model.nu)
            self.support_masks[k][np.concatenate([self.pelvis_joints, self.leg_joints[1 - k]])] = (
                1.0
            )
        self._offset_rad = np.zeros(mj_model.nu)
        self._v_prev = np.zeros(model.nv)
        self._a = np.zeros(model.nv)  # qdd of the ideal model, base included
        self._a_held = np.zeros(model.nv)  # the same with the base held unaccelerated
        self._started = False
        self.torque_nm = np.zeros(mj_model.nu)  # the last torque term's tau_d (0 where none)
        self.contact_wrench = np.zeros(12)  # the last (left, right) sole wrenches (LOCAL)
        self.ctrl = np.zeros(mj_model.nu)
        self._no_support = np.zeros(0)  # support_tau without the support term
        # compile (or load) the kernels now, not in an episode's first ticks
        q, v, nu = pin.neutral(model), np.zeros(model.nv), mj_model.nu
        velocity_targets(q, v, self.velocity_gain_s, np.zeros(nu), False, self.dt_s, v.copy(),
                         v.copy(), v.copy())  # fmt: skip
        add_torque_targets(v, self._masks[-1], False, self._no_support, self.support_masks[-1],
                           self.inverse_kp, *(np.zeros(nu) for _ in range(3)))  # fmt: skip
        if self.support:
            for swing in (0, -1):
                self.support_torque(q, v, v, swing)
            self.contact_wrench[:] = 0.0

    def targets(self, q: np.ndarray, v: np.ndarray, swing: int, cop_xy=None) -> np.ndarray:
        """Position targets (24,) [rad] for ideal q (nq,), qd v (nv,), the swing foot
        (0 left, 1 right, -1 none) and the desired centre of pressure (world x, y) [m] that
        splits a double support's load (None: under the base). Returns an internal buffer,
        overwritten by the next call."""
        ctrl, a, held = self.ctrl, self._a, self._a_held
        started = self._started and self.torque
        velocity_targets(q, v, self.velocity_gain_s, ctrl, started, self.dt_s, self._v_prev, a,
                         held)  # fmt: skip
        if not self.torque:
            return ctrl
        self._started = True
        # the base held unaccelerated (held[6:] = a[6:]): only subtree torques are used
        tau = pin.rnea(self._model, self._data, q, v, held)
        support_tau = self._no_support
        if self.support:
            support_tau = self.support_torque(q, v, a, swing, cop_xy)
        add_torque_targets(tau, self._masks[swing], self.support, support_tau,
                           self.support_masks[swing], self.inverse_kp, self.torque_nm,
                           self._offset_rad, ctrl)  # fmt: skip
        return ctrl

    def support_torque(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, swing: int, cop_xy=None
    ) -> np.ndarray:
        """Joint torques (24,) [Nm] of the motion (q, v, a) (base included) carried by the
        stance sole (swing 0 or 1) or both soles (-1), split by the desired centre of
        pressure ``cop_xy`` (world x, y [m]; None: under the base) (module docstring); the
        sole wrenches go to :attr:`contact_wrench`."""
        model, data = self._model, self._data
        tau = pin.rnea(model, data, q, v, a)
        pin.computeJointJacobians(model, data, q)
        if swing >= 0:
            stance = 1 - swing
            jac = pin.getFrameJacobian(model, data, self._soles[stance], pin.LOCAL)
            out, info = single_support(tau, jac, stance, self.contact_wrench)
        else:
            jl = pin.getFrameJacobian(model, data, self._soles[0], pin.LOCAL)
            jr = pin.getFrameJacobian(model, data, self._soles[1], pin.LOCAL)
            for fid in self._soles:
                pin.updateFramePlacement(model, data, fid)
            left, right = support_shares(q[:2] if cop_xy is None else cop_xy, *self._sole_xy)
            out, info = double_support(
                tau, jl, jr, left, right, self._base12, self._w12, self.contact_wrench
            )
        if info != 0:
            raise np.linalg.LinAlgError(f"singular support wrench system (dgesv info {info})")
        return out
