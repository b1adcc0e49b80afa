"""The kinematic model of the paper, eqs. (10)-(13): resolved motion rate control.

    qd = J_w^# (wd_d + K (w_d - w(q))) - (I - J_w^# J_w) grad H_y              (10)

One implementation serves both places where the law runs: the whole-body controller at
1.5 ms (`sim/controller.py`, which sends the integrated q to the position servos) and the
prediction of a whole step at 9 ms (`optimizer/`). Both call :meth:`ControlLaw.velocity`.

Task space w (m = 18 rows, world frame): CoM position (3), upper-body (`torso`)
orientation (3), left sole 6D pose (3 + 3), right sole 6D pose (3 + 3).
Joint space: the floating base (6) and the joints except the toes and the head (20), n = 26:
the toes are held at zero (the feet stay flat; the toe segment is a passive part of the
sole), the head is held where it is (it only carries the camera).

J_w^# is the damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1; the closed-loop term
K (w_d - w(q)) corrects task drift of the integration. H_y, minimised in the nullspace, sums
- joint-limit avoidance: k_jl * sum_i ((q_i - q_c,i) / (q_max,i - q_min,i))^2 with q_c the
  nominal posture `home` (which lies well inside every range) instead of the range's middle:
  the middle of the shoulders' ranges (-60..170, -120..1.5 degrees) would lift the arms
  sideways and forward,
- nominal posture: k_post * 1/2 sum_i (q_i - q_c,i)^2 over the active joints, a weak pull
  that keeps the redundant joints (pelvis, arms) from drifting under the other criteria,
- vertical angular momentum: k_am * 1/2 L_z^2 with L_z = A_z qd (A_z the z row of the
  centroidal momentum matrix), evaluated with the previous call's qd (a velocity criterion
  has no position gradient; this is its gradient with respect to qd),
- (self-collision avoidance comes with the collision model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from sim.kinematics import load_pin_model, mj_to_pin_q
from sim.robot_model import JOINT_NAMES, home_qpos

FEET = ("left", "right")
HELD_JOINTS = ("left_toe", "right_toe", "head_pan", "head_tilt")
N_TASK = 18


@dataclass(frozen=True)
class ControlConfig:
    """Gains of the control law.

    Attributes:
        damping: lambda of the damped pseudo-inverse [-].
        k_task_per_s: Drift correction gain K [1/s] (position and orientation rows).
        k_joint_limit: Weight of the joint-limit criterion [rad^2/s per unit H].
        k_angular_momentum: Weight of the vertical angular momentum criterion.
        k_posture_per_s: Weight of the nominal-posture criterion [1/s].
    """

    damping: float = 1e-3
    k_task_per_s: float = 20.0
    k_joint_limit: float = 0.2
    k_angular_momentum: float = 0.05
    k_posture_per_s: float = 2.0

    def __post_init__(self) -> None:
        if self.damping < 0:
            raise ValueError(f"damping must be >= 0, got {self.damping}")
        if self.k_task_per_s < 0:
            raise ValueError(f"k_task_per_s must be >= 0, got {self.k_task_per_s}")


@dataclass
class TaskReference:
    """w_d and wd_d at one instant (world frame); arrays are overwritten in place."""

    com_pos_m: np.ndarray  # (3,)
    com_vel_mps: np.ndarray  # (3,)
    torso_rot: np.ndarray  # (3, 3) R_world_torso
    torso_omega_radps: np.ndarray  # (3,)
    foot_pos_m: np.ndarray  # (2, 3) left, right sole frames
    foot_rot: np.ndarray  # (2, 3, 3)
    foot_vel_mps: np.ndarray  # (2, 3)
    foot_omega_radps: np.ndarray  # (2, 3)

    @classmethod
    def zeros(cls) -> TaskReference:
        return cls(
            np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros((2, 3)),
            np.tile(np.eye(3), (2, 1, 1)), np.zeros((2, 3)), np.zeros((2, 3)),
        )


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ControlLaw:
    """Eq. (10) on Lola's pinocchio model; one instance per thread of integration."""

    def __init__(self, config: ControlConfig = ControlConfig(), model: pin.Model | None = None):
        self.config = config
        self.model = model if model is not None else load_pin_model()
        self.data = self.model.createData()
        m = self.model
        self.torso_frame = m.getFrameId("torso", pin.BODY)
        self.sole_frames = [m.getFrameId(f"{foot}_sole") for foot in FEET]
        held = {6 + JOINT_NAMES.index(j) for j in HELD_JOINTS}
        self.active_dofs = np.array([i for i in range(m.nv) if i not in held])  # (26,)
        self.n_active = self.active_dofs.size
        # joint-limit criterion on the active joints (base rows: zero)
        lo = m.lowerPositionLimit[7:]
        hi = m.upperPositionLimit[7:]
        self._q_mid = mj_to_pin_q(home_qpos())[7:]  # nominal posture q_c
        self._inv_range2 = 1.0 / (hi - lo) ** 2
        self._active_joint_mask = self.active_dofs >= 6
        self._active_joint_idx = self.active_dofs[self._active_joint_mask] - 6
        # preallocated work arrays
        self.J = np.zeros((N_TASK, m.nv))  # full task Jacobian (world frame)
        self.error = np.zeros(N_TASK)  # w_d - w(q)
        self.xd = np.zeros(N_TASK)
        self.grad_h = np.zeros(self.n_active)
        self._eye = np.eye(N_TASK)
        self.v = np.zeros(m.nv)
        self.v_prev = np.zeros(m.nv)
        self.com_m = np.zeros(3)

    # ------------------------------------------------------------------------------------
    def kinematics(self, q: np.ndarray) -> None:
        """Forward kinematics, the task Jacobian J (18 x nv) and the task values at q."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        self.J[0:3] = pin.jacobianCenterOfMass(m, d, False)
        self.com_m[:] = d.com[0]
        self.J[3:6] = pin.getFrameJacobian(m, d, self.torso_frame, pin.LOCAL_WORLD_ALIGNED)[3:]
        for k, fid in enumerate(self.sole_frames):
            self.J[6 + 6 * k : 12 + 6 * k] = pin.getFrameJacobian(
                m, d, fid, pin.LOCAL_WORLD_ALIGNED
            )

    def task_error(self, ref: TaskReference) -> np.ndarray:
        """w_d - w(q) (18,) after :meth:`kinematics`: positions and rotation vectors."""
        d, e = self.data, self.error
        e[0:3] = ref.com_pos_m - self.com_m
        e[3:6] = pin.log3(ref.torso_rot @ d.oMf[self.torso_frame].rotation.T)
        for k, fid in enumerate(self.sole_frames):
            oMf = d.oMf[fid]
            e[6 + 6 * k : 9 + 6 * k] = ref.foot_pos_m[k] - oMf.translation
            e[9 + 6 * k : 12 + 6 * k] = pin.log3(ref.foot_rot[k] @ oMf.rotation.T)
        return e

    def nullspace_gradient(self, q: np.ndarray) -> np.ndarray:
        """grad H_y over the active dofs (26,) at q (uses the previous call's qd)."""
        cfg, g = self.config, self.grad_h
        g[:] = 0.0
        dq = q[7:][self._active_joint_idx] - self._q_mid[self._active_joint_idx]
        g[self._active_joint_mask] = (
            2.0 * cfg.k_joint_limit * self._inv_range2[self._active_joint_idx] + cfg.k_posture_per_s
        ) * dq
        if cfg.k_angular_momentum > 0.0:
            A_z = pin.computeCentroidalMap(self.model, self.data, q)[5]  # (nv,)
            g += cfg.k_angular_momentum * A_z[self.active_dofs] * (A_z @ self.v_prev)
        return g

    def velocity(self, q: np.ndarray, ref: TaskReference) -> np.ndarray:
        """Eq. (10): qd (nv,) in pinocchio's tangent space at q for the reference `ref`."""
        self.kinematics(q)
        e = self.task_error(ref)
        xd = self.xd
        xd[0:3] = ref.com_vel_mps
        xd[3:6] = ref.torso_omega_radps
        xd[6:9] = ref.foot_vel_mps[0]
        xd[9:12] = ref.foot_omega_radps[0]
        xd[12:15] = ref.foot_vel_mps[1]
        xd[15:18] = ref.foot_omega_radps[1]
        xd += self.config.k_task_per_s * e
        g = self.nullspace_gradient(q)
        Ja = self.J[:, self.active_dofs]  # (18, 26)
        lam2 = self.config.damping**2
        y = np.linalg.solve(Ja @ Ja.T + lam2 * self._eye, xd + Ja @ g)
        self.v[:] = 0.0
        self.v[self.active_dofs] = Ja.T @ y - g
        self.v_prev[:] = self.v
        return self.v

    def reset(self) -> None:
        self.v_prev[:] = 0.0
