"""Pinocchio model of Lola from the same MJCF, and the MuJoCo <-> pinocchio state conversion.

Conventions (both built from `sim/assets/lola.xml`, the joint order is the same):
- MuJoCo qpos = [p_world_root (3), quat_world_root (w, x, y, z), joints (24)],
  qvel = [v_root in world frame (3), omega_root in root frame (3), joint rates (24)].
- pinocchio q = [p_world_root (3), quat (x, y, z, w), joints (24)],
  v = [v_root in root frame (3), omega_root in root frame (3), joint rates (24)].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robot.model import LOLA_XML


def load_pin_model() -> pin.Model:
    """Kinematic/inertial model of Lola with a free-flyer root (from the MJCF's free joint)."""
    return pin.buildModelFromMJCF(str(LOLA_XML))


def _quat_wxyz_to_rot(qw: float, qx: float, qy: float, qz: float) -> np.ndarray:
    return pin.Quaternion(qw, qx, qy, qz).normalized().toRotationMatrix()


def mj_to_pin_q(qpos: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """MuJoCo qpos (nq,) -> pinocchio q (nq,)."""
    q = np.array(qpos, dtype=float, copy=True) if out is None else out
    if out is not None:
        q[:] = qpos
    q[3:6] = qpos[4:7]
    q[6] = qpos[3]
    return q


def pin_to_mj_q(q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """pinocchio q (nq,) -> MuJoCo qpos (nq,)."""
    qpos = np.array(q, dtype=float, copy=True) if out is None else out
    if out is not None:
        qpos[:] = q
    qpos[3] = q[6]
    qpos[4:7] = q[3:6]
    return qpos


def mj_to_pin_v(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """MuJoCo qvel (nv,) -> pinocchio v (nv,): the root's linear velocity into the root frame."""
    v = np.array(qvel, dtype=float, copy=True)
    R_world_root = _quat_wxyz_to_rot(*qpos[3:7])
    v[:3] = R_world_root.T @ qvel[:3]
    return v


def pin_to_mj_v(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """pinocchio v (nv,) -> MuJoCo qvel (nv,): the root's linear velocity into the world frame."""
    qvel = np.array(v, dtype=float, copy=True)
    R_world_root = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().toRotationMatrix()
    qvel[:3] = R_world_root @ v[:3]
    return qvel


def jacobian_pin_to_mj(J_pin: np.ndarray, R_world_root: np.ndarray) -> np.ndarray:
    """A world-frame Jacobian w.r.t. pinocchio v -> the same w.r.t. MuJoCo qvel (columns 0-2)."""
    J = J_pin.copy()
    J[:, :3] = J_pin[:, :3] @ R_world_root.T
    return J


def joint_supports(model: pin.Model) -> np.ndarray:
    """0/1 masks (njoints, nv): row j marks the columns of v that move joint j (its
    supporting joints, the floating base included; the universe row is zero)."""
    out = np.zeros((model.njoints, model.nv))
    for j in range(1, model.njoints):
        for s in model.supports[j]:
            if s > 0:
                iv, nv_s = model.joints[s].idx_v, model.joints[s].nv
                out[j, iv : iv + nv_s] = 1.0
    return out
