"""How far the simulated joints go past their margined ranges (summary.json's
`metrics.joint_limit_excess_deg`).

The control law keeps its ideal model's joints inside the ranges less the controller's
margins (5 degrees, 2 for shoulder adduction; `robot/joint_limits.py`); the position servos
then follow with lag and compliance. After every tick this reads MuJoCo's joint angles and
keeps, per joint, the largest excursion past the margined range (negative: how far inside
it stayed at its closest).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit

from robot.joint_limits import joint_margins_rad
from robot.model import JOINT_NAMES

#: How far past its margined range a simulated joint may go (the servos' lag and
#: compliance) before `lola run --check` fails: 1 degree (issue 13's "joint limits that
#: hold": the ideal model stays inside the margined ranges, MuJoCo within 1 degree of them).
JOINT_EXCESS_TOLERANCE_DEG = 1.0


@njit(cache=True)
def _keep_excess(qpos, qpos_adr, lo, hi, excess):
    """excess = max(excess, q - hi, lo - q) per joint, q = qpos[qpos_adr] [rad]."""
    for j in range(qpos_adr.size):
        q = qpos[qpos_adr[j]]
        e = max(q - hi[j], lo[j] - q)
        if e > excess[j] or e != e:  # NaN stays, as numpy's maximum keeps it
            excess[j] = e


class JointRangeMonitor:
    """Largest excursion of each actuated joint past its margined range over the episode."""

    def __init__(self, model: mujoco.MjModel, prefix: str = "lola/") -> None:
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + n) for n in JOINT_NAMES]
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in ids])
        ranges = np.array([model.jnt_range[j] for j in ids])
        margin = joint_margins_rad()
        self.lo, self.hi = ranges[:, 0] + margin, ranges[:, 1] - margin
        self.excess_rad = np.full(len(JOINT_NAMES), -np.inf)
        _keep_excess(np.zeros(model.nq), self.qpos_adr, self.lo, self.hi, self.lo.copy())

    def update(self, data: mujoco.MjData) -> None:
        """After a tick (no allocation; one compiled call: a tick's five numpy calls on
        24-vectors cost more than the arithmetic)."""
        _keep_excess(data.qpos, self.qpos_adr, self.lo, self.hi, self.excess_rad)

    def worst(self) -> dict:
        """{"joint": name, "deg": its largest excursion past the margined range}."""
        j = int(np.argmax(self.excess_rad))
        return {"joint": JOINT_NAMES[j], "deg": round(math.degrees(float(self.excess_rad[j])), 3)}
