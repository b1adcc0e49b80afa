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
from scipy.linalg.lapack import dposv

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


class TaskReference:
    """w_d and wd_d at one instant (world frame), in flat arrays that are overwritten in place.

    Storage: `pos` holds the CoM (3) and both soles' positions (2 x 3); `rot` the rotations
    R_world_torso, R_world_left_sole, R_world_right_sole (3, 3, 3); `vel` the task velocity
    wd_d in the row order of the task Jacobian (18,). The named attributes are views.
    """

    def __init__(self) -> None:
        self.pos = np.zeros(9)
        self.rot = np.tile(np.eye(3), (3, 1, 1))
        self.vel = np.zeros(N_TASK)
        self.com_pos_m = self.pos[0:3]  # (3,)
        self.foot_pos_m = self.pos[3:9].reshape(2, 3)  # (2, 3) left, right sole origins
        self.torso_rot = self.rot[0]  # (3, 3)
        self.foot_rot = self.rot[1:3]  # (2, 3, 3)
        self.com_vel_mps = self.vel[0:3]
        self.torso_omega_radps = self.vel[3:6]
        self.foot_vel_mps = self.vel[6:18].reshape(2, 6)[:, 0:3]  # (2, 3)
        self.foot_omega_radps = self.vel[6:18].reshape(2, 6)[:, 3:6]  # (2, 3)

    @classmethod
    def zeros(cls) -> TaskReference:
        return cls()

    def copy(self) -> TaskReference:
        other = TaskReference()
        other.pos[:] = self.pos
        other.rot[:] = self.rot
        other.vel[:] = self.vel
        return other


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
        self._jl_gain = 2.0 * config.k_joint_limit * self._inv_range2 + config.k_posture_per_s
        # preallocated work arrays
        self.J = np.zeros((N_TASK, m.nv))  # full task Jacobian (world frame)
        self.error = np.zeros(N_TASK)  # w_d - w(q)
        self.xd = np.zeros(N_TASK)
        self.grad_h = np.zeros(m.nv)  # zero on the base and the held joints
        self._held_dofs = np.array(sorted(held))
        self._lam2_eye = self.config.damping**2 * np.eye(N_TASK)
        self.v = np.zeros(m.nv)
        self.v_prev = np.zeros(m.nv)
        self.com_m = np.zeros(3)
        self._R = np.zeros((3, 3, 3))
        self._rot_err = np.zeros((3, 3))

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
        """w_d - w(q) (18,) after :meth:`kinematics`.

        Positions: differences. Orientations: e_o = 1/2 vee(R_e - R_e^T) with
        R_e = R_d R^T, i.e. sin(angle) * axis of the rotation from the current to the desired
        frame (Luh, Walker and Paul's orientation error): equal to the rotation vector to
        first order, and cheap; the errors the law corrects are small.
        """
        d, e = self.data, self.error
        oMf = d.oMf
        torso, left, right = (
            oMf[self.torso_frame],
            oMf[self.sole_frames[0]],
            oMf[self.sole_frames[1]],
        )
        R = self._R
        R[0], R[1], R[2] = torso.rotation, left.rotation, right.rotation
        np.subtract(ref.com_pos_m, self.com_m, out=e[0:3])
        np.subtract(ref.foot_pos_m[0], left.translation, out=e[6:9])
        np.subtract(ref.foot_pos_m[1], right.translation, out=e[12:15])
        Re = np.matmul(ref.rot, R.transpose(0, 2, 1))  # (3, 3, 3)
        rot_err = self._rot_err
        rot_err[:, 0] = Re[:, 2, 1] - Re[:, 1, 2]
        rot_err[:, 1] = Re[:, 0, 2] - Re[:, 2, 0]
        rot_err[:, 2] = Re[:, 1, 0] - Re[:, 0, 1]
        rot_err *= 0.5
        e[3:6] = rot_err[0]
        e[9:12] = rot_err[1]
        e[15:18] = rot_err[2]
        return e

    def nullspace_gradient(self, q: np.ndarray) -> np.ndarray:
        """grad H_y (nv,) at q: zero on the base and the held joints (uses the last qd)."""
        cfg, g = self.config, self.grad_h
        np.multiply(self._jl_gain, q[7:] - self._q_mid, out=g[6:])
        if cfg.k_angular_momentum > 0.0:
            A_z = pin.computeCentroidalMap(self.model, self.data, q)[5]  # (nv,)
            g += (cfg.k_angular_momentum * float(A_z @ self.v_prev)) * A_z
        g[:6] = 0.0
        g[self._held_dofs] = 0.0
        return g

    def velocity(self, q: np.ndarray, ref: TaskReference) -> np.ndarray:
        """Eq. (10): qd (nv,) in pinocchio's tangent space at q for the reference `ref`."""
        self.kinematics(q)
        e = self.task_error(ref)
        xd = self.xd
        np.multiply(e, self.config.k_task_per_s, out=xd)
        xd += ref.vel
        g = self.nullspace_gradient(q)
        J = self.J  # (18, nv), the held joints' columns are zero
        J[:, self._held_dofs] = 0.0
        _, y, info = dposv(J @ J.T + self._lam2_eye, xd + J @ g)
        if info != 0:
            raise np.linalg.LinAlgError(f"task-space system not positive definite (info {info})")
        np.subtract(J.T @ y, g, out=self.v)
        self.v_prev[:] = self.v
        return self.v

    def reset(self) -> None:
        self.v_prev[:] = 0.0
