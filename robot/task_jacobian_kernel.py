"""The task Jacobian and the CoM from pinocchio's joint Jacobians in one compiled call
(`ControlLaw.kinematics`).

After `pin.computeJointJacobians` (the WORLD joint Jacobians data.J, the joint placements
data.oMi) and `pin.updateFramePlacements` (data.oMf), the 18 task rows are arithmetic on
those arrays: pinocchio's `jacobianCenterOfMass` (mass-weighted levers summed from the
leaves to the root) and `getFrameJacobian(LOCAL_WORLD_ALIGNED)` of the upper body (its
angular rows) and of both soles. As four binding calls that each allocate and return a
matrix, copied into the task Jacobian, they were half of the kinematics of every control
tick and every prediction sample. :class:`TaskJacobian` reproduces pinocchio's
arithmetic in pinocchio's order, so the rows are pinocchio's to the bit
(`tests/test_task_jacobian_kernel.py` compares them at random configurations):

- CoM: per joint i, m_i (R_i c_i + t_i) with its inertia's mass m_i and lever c_i, summed
  into the parents from the last joint to the first; column j of joint i is
  (M_i J_lin,j - C_i x J_ang,j) / M, with M_i and C_i the subtree's mass and mass-weighted
  CoM sum, M the robot's mass; the CoM is C_0 / M.
- A frame's rows at its world position p, on the columns that move its parent joint (zero
  elsewhere): angular J_ang,j, linear J_lin,j - p x J_ang,j.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numba import njit

from robot.kinematics import joint_supports
from robot.placement_views import placement_view


@njit(cache=True)
def _cross_sub(out, a, p, b):
    """out = a - p x b (3,), in Eigen's order of the cross product's terms."""
    out[0] = a[0] - (p[1] * b[2] - p[2] * b[1])
    out[1] = a[1] - (p[2] * b[0] - p[0] * b[2])
    out[2] = a[2] - (p[0] * b[1] - p[1] * b[0])


@njit(cache=True)
def task_jacobian(oMi, oMf, J_world, mass, lever, parent, idx_v, nv_joint, frames, supports,
                  com_sum, mass_sum, J, com):  # fmt: skip
    """Rows 0:3 (CoM), 3:6 (upper body, angular), 6:12 and 12:18 (left and right sole) of
    the task Jacobian J (18, nv) and the CoM com (3,) [m] (module docstring).

    Args:
        oMi, oMf: Live placement views of data.oMi and data.oMf (n, 12).
        J_world: data.J (6, nv), WORLD joint Jacobians.
        mass, lever, parent, idx_v, nv_joint: Per joint (njoints,): inertia's mass [kg] and
            lever (njoints, 3) [m], parent joint, first column, columns.
        frames: Frame indices (3,) of the upper body and the soles; supports (3, nv): 1 on
            the columns that move each one's parent joint.
        com_sum, mass_sum: Scratch (njoints, 3), (njoints,).
    """
    nj = mass.size
    com_sum[0, :] = 0.0
    mass_sum[0] = 0.0
    for i in range(1, nj):
        m = mass[i]
        mass_sum[i] = m
        for r in range(3):
            x = oMi[i, r] * lever[i, 0] + oMi[i, 3 + r] * lever[i, 1] + oMi[i, 6 + r] * lever[i, 2]
            com_sum[i, r] = m * (x + oMi[i, 9 + r])
    lin = np.empty(3)
    for i in range(nj - 1, 0, -1):
        p = parent[i]
        for r in range(3):
            com_sum[p, r] += com_sum[i, r]
        mass_sum[p] += mass_sum[i]
        m = mass_sum[i]
        c = com_sum[i]
        for k in range(nv_joint[i]):
            col = idx_v[i] + k
            a = J_world[3:6, col]
            for r in range(3):
                lin[r] = m * J_world[r, col]
            _cross_sub(J[0:3, col], lin, c, a)
    total = mass_sum[0]
    for col in range(J.shape[1]):
        for r in range(3):
            J[r, col] /= total
    for r in range(3):
        com[r] = com_sum[0, r] / total
    for f in range(3):
        p = oMf[frames[f], 9:12]
        for col in range(J.shape[1]):
            if supports[f, col] == 0.0:
                if f == 0:
                    J[3:6, col] = 0.0
                else:
                    J[6 * f : 6 * f + 6, col] = 0.0
                continue
            a = J_world[3:6, col]
            if f == 0:
                J[3:6, col] = a
            else:
                row = 6 * f
                _cross_sub(J[row : row + 3, col], J_world[0:3, col], p, a)
                J[row + 3 : row + 6, col] = a


class TaskJacobian:
    """The constants and views :func:`task_jacobian` reads for one pinocchio data object."""

    def __init__(self, model: pin.Model, data: pin.Data, frames: list[int]) -> None:
        nj = model.njoints
        self._data = data  # owns the memory the placement views read
        self.oMi = placement_view(data.oMi)
        self.oMf = placement_view(data.oMf)
        self.J_world = data.J  # a live view (6, nv)
        self.mass = np.array([model.inertias[i].mass for i in range(nj)])
        self.lever = np.array([model.inertias[i].lever for i in range(nj)])
        self.parent = np.array(model.parents, dtype=np.int64)
        self.idx_v = np.array([model.joints[i].idx_v for i in range(nj)], dtype=np.int64)
        self.nv_joint = np.array([model.joints[i].nv for i in range(nj)], dtype=np.int64)
        self.nv_joint[0] = 0  # the universe has no columns
        self.frames = np.array(frames, dtype=np.int64)
        supports = joint_supports(model)
        self.supports = np.array([supports[model.frames[f].parentJoint] for f in frames])
        self._com_sum = np.zeros((nj, 3))
        self._mass_sum = np.zeros(nj)
        self(np.zeros((18, model.nv)), np.zeros(3))  # compiles (or loads) the kernel now

    def __call__(self, J: np.ndarray, com: np.ndarray) -> None:
        """J (18, nv) rows and com (3,) from the data's current joint Jacobians and
        placements (after computeJointJacobians and updateFramePlacements)."""
        task_jacobian(self.oMi, self.oMf, self.J_world, self.mass, self.lever, self.parent,
                      self.idx_v, self.nv_joint, self.frames, self.supports, self._com_sum,
                      self._mass_sum, J, com)  # fmt: skip


__all__ = ["TaskJacobian", "task_jacobian"]
