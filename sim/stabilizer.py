"""Stabiliser: closes the loop on the simulated sensors by modifying the references w_d.

Like Lola's stabilisation unit (a hybrid position/force control, Buschmann et al. 2011),
it never commands joints: it changes the task-space references that the whole-body
controller then tracks on its ideal model, and the position servos carry the change to
the robot. Three loops, all on sensors only (IMU, ankle force/torque sensors):

1. Upper-body inclination control (IMU). A stiff, position-controlled robot that deviates
   from its plan does so by rotating as a whole about an edge of its support: the IMU sees
   it as an inclination of the upper body. The loop asks for a shift of the contact point
   (the ZMP) toward the side the robot leans to, which produces a restoring moment:
   dp = K_p phi + K_d phi_dot (forward for a forward lean, to the right for a lean to the
   right), added to the pattern's reference CoP and limited in length.
2. Foot torque (damping) control (F/T sensors). Each loaded foot that the plan has on the
   ground tracks its share of the desired CoP: the foot's roll and pitch in the reference
   are turned at a rate proportional to the CoP error in the foot frame (toe down to move
   the CoP forward, the inner edge down to move it inward), with a leak back to flat.
   Turning the ideal foot about its sole point turns the real body relative to its real,
   flat foot: that is how a position-controlled ankle makes a torque.
3. Foot force difference control (F/T sensors), in double support: the desired vertical
   forces follow from where the desired CoP lies between the feet; the difference between
   desired and measured force difference raises one foot and lowers the other in the
   reference, with a leak; it decays to zero in single support.
Feet that the plan has in the air return to their planned pose (the modifications leak
with a short time constant), so every touch-down starts flat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.walking_pattern import MassModel, StepPattern, TaskSamples
from robot.control_law import TaskReference
from robot.model import CONTROL_PERIOD_S
from sim.sensors import SensorReadings
from sim.stabilizer_kernel import FEET_PARAMS, feet_loops


@dataclass(frozen=True)
class StabilizerConfig:
    """Gains and limits of the stabiliser.

    Attributes:
        incline_kp_m_per_rad: ZMP shift per radian of upper-body inclination [m/rad].
        incline_kd_m_s_per_rad: ZMP shift per rad/s of inclination rate [m s/rad].
        max_zmp_shift_m: Limit of that shift [m].
        ankle_kp: Support-foot rotation per radian of upper-body inclination [-].
        ankle_kd_s: Support-foot rotation per rad/s of inclination rate [s].
        ankle_filter_s: Time constant with which the foot follows that target [s].
        swing_leak_s: Leak time constant of an unloaded / swinging foot's changes [s].
        max_foot_rot_rad: Limit of a foot's roll and pitch change [rad].
        force_gain_m_per_n_s: Height change rate per N of force-difference error [m/(N s)].
        force_leak_s: Leak time constant of the height difference [s].
        max_height_diff_m: Limit of the height difference [m].
        cop_margin_m: The desired CoP is kept this far inside the sole [m].
    """

    incline_kp_m_per_rad: float = 0.6
    incline_kd_m_s_per_rad: float = 0.05
    max_zmp_shift_m: float = 0.06
    ankle_kp: float = 0.0
    ankle_kd_s: float = 0.1
    ankle_filter_s: float = 0.02
    swing_leak_s: float = 0.08
    max_foot_rot_rad: float = 0.12
    force_gain_m_per_n_s: float = 2e-4
    force_leak_s: float = 0.4
    max_height_diff_m: float = 0.03
    cop_margin_m: float = 0.015


class Stabilizer:
    """Modifies the references of each control tick from the sensor readings."""

    def __init__(
        self,
        config: StabilizerConfig,
        masses: MassModel,
        *,
        enabled: bool = True,
        dt_s: float = CONTROL_PERIOD_S,
    ):
        self.config = config
        self.masses = masses
        self.enabled = enabled
        self.dt_s = dt_s
        self.foot_rot = np.zeros((2, 2))  # (foot, [roll, pitch]) changes [rad]
        self._height_m = np.zeros(1)  # z_right - z_left change [m] (height_diff_m)
        self.zmp_shift_m = np.zeros(2)  # last dp, world [m]
        self.cop_desired_m = np.zeros(2)  # last desired CoP, world [m]
        self._feet_params = np.array(
            [getattr(config, name) for name in FEET_PARAMS[:-1]] + [float(dt_s)]
        )
        # compiles (or loads) it now, not in an episode's first tick, with the argument
        # types of update()'s calls (the reference's rates are strided views of its `vel`)
        ref = TaskReference()
        feet_loops(np.zeros((2, 2)), np.zeros(1), ref.foot_rot, ref.foot_omega_radps,
                   ref.foot_pos_m, ref.foot_vel_mps, np.ones((1, 2), bool)[0],
                   SensorReadings().loaded, SensorReadings().force_n, 0.0, 0.0, 0.0, 0.0,
                   self._feet_params)  # fmt: skip

    @property
    def height_diff_m(self) -> float:
        """The force difference control's z_right - z_left change [m]."""
        return float(self._height_m[0])

    def start_step(self, pattern: StepPattern) -> None:
        self.pattern = pattern

    def update(
        self,
        t_s: float,
        ref: TaskReference,
        samples: TaskSamples,
        i: int,
        readings: SensorReadings,
    ) -> None:
        """Modify `ref` (the pattern's sample `i`) in place (scalar math: it runs every tick)."""
        if not self.enabled:
            return
        cfg = self.config
        # 1. inclination -> ZMP shift (in the upper body's heading frame)
        R = readings.torso_rot
        r20, r21, r22 = float(R[2, 0]), float(R[2, 1]), float(R[2, 2])
        roll = math.atan2(r21, r22)
        pitch = math.atan2(-r20, math.hypot(r21, r22))
        wx, wy = float(readings.gyro_radps[0]), float(readings.gyro_radps[1])
        fwd = cfg.incline_kp_m_per_rad * pitch + cfg.incline_kd_m_s_per_rad * wy
        left = -(cfg.incline_kp_m_per_rad * roll + cfg.incline_kd_m_s_per_rad * wx)
        yaw = math.atan2(float(R[1, 0]), float(R[0, 0]))
        c, s = math.cos(yaw), math.sin(yaw)
        dpx, dpy = c * fwd - s * left, s * fwd + c * left
        n = math.hypot(dpx, dpy)
        if n > cfg.max_zmp_shift_m:
            dpx, dpy = dpx * cfg.max_zmp_shift_m / n, dpy * cfg.max_zmp_shift_m / n
        self.zmp_shift_m[0], self.zmp_shift_m[1] = dpx, dpy
        px, py = float(samples.cop_m[i, 0]) + dpx, float(samples.cop_m[i, 1]) + dpy
        self.cop_desired_m[0], self.cop_desired_m[1] = px, py
        ref.cop_m[0], ref.cop_m[1] = px, py
        # 2. ankle strategy: each loaded support foot turns with the body's inclination;
        # 3. force difference in double support (sim/stabilizer_kernel.py, one call)
        lim = cfg.max_foot_rot_rad
        t_roll = min(lim, max(-lim, cfg.ankle_kp * roll + cfg.ankle_kd_s * wx))
        t_pitch = min(lim, max(-lim, cfg.ankle_kp * pitch + cfg.ankle_kd_s * wy))
        feet_loops(self.foot_rot, self._height_m, ref.foot_rot, ref.foot_omega_radps,
                   ref.foot_pos_m, ref.foot_vel_mps, samples.in_contact[i], readings.loaded,
                   readings.force_n, px, py, t_roll, t_pitch, self._feet_params)  # fmt: skip
