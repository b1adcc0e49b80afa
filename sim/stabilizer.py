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

from optimizer.control_law import TaskReference
from planner.walking_pattern import MassModel, StepPattern, TaskSamples
from sim.sensors import SensorReadings

#: Sole rectangle in the sole frame [m]: x from heel to toe tip, y half width.
SOLE_X_M = (-0.08, 0.18)
SOLE_HALF_WIDTH_M = 0.06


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


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class Stabilizer:
    """Modifies the references of each control tick from the sensor readings."""

    def __init__(
        self, config: StabilizerConfig, masses: MassModel, *, enabled: bool = True,
        dt_s: float = 0.0015,
    ):
        self.config = config
        self.masses = masses
        self.enabled = enabled
        self.dt_s = dt_s
        self.foot_rot = np.zeros((2, 2))  # (foot, [roll, pitch]) changes [rad]
        self.height_diff_m = 0.0  # z_right - z_left change [m]
        self.zmp_shift_m = np.zeros(2)  # last dp, world [m]
        self.cop_desired_m = np.zeros(2)  # last desired CoP, world [m]

    def start_step(self, pattern: StepPattern) -> None:
        self.pattern = pattern

    def update(
        self, t_s: float, ref: TaskReference, samples: TaskSamples, i: int,
        readings: SensorReadings,
    ) -> None:
        """Modify `ref` (the pattern's sample `i`) in place."""
        if not self.enabled:
            return
        cfg, dt = self.config, self.dt_s
        # 1. inclination -> ZMP shift (in the upper body's heading frame)
        R = readings.torso_rot
        roll = math.atan2(R[2, 1], R[2, 2])
        pitch = math.atan2(-R[2, 0], math.hypot(R[2, 1], R[2, 2]))
        w = readings.gyro_radps  # torso frame: x roll rate, y pitch rate
        fwd = cfg.incline_kp_m_per_rad * pitch + cfg.incline_kd_m_s_per_rad * w[1]
        left = -(cfg.incline_kp_m_per_rad * roll + cfg.incline_kd_m_s_per_rad * w[0])
        yaw = math.atan2(R[1, 0], R[0, 0])
        c, s = math.cos(yaw), math.sin(yaw)
        dp = np.array([c * fwd - s * left, s * fwd + c * left])
        n = float(np.linalg.norm(dp))
        if n > cfg.max_zmp_shift_m:
            dp *= cfg.max_zmp_shift_m / n
        self.zmp_shift_m[:] = dp
        p_d = samples.cop_m[i] + dp
        self.cop_desired_m[:] = p_d
        contact = samples.in_contact[i]
        f_total = float(readings.force_n[:, 2].sum())
        share = np.array([0.5, 0.5])
        if contact[0] and contact[1]:
            a, b = ref.foot_pos_m[0, :2], ref.foot_pos_m[1, :2]
            ab = b - a
            alpha = float(np.clip(np.dot(p_d - a, ab) / max(np.dot(ab, ab), 1e-9), 0.0, 1.0))
            share = np.array([1.0 - alpha, alpha])
        # 2. ankle strategy: each loaded support foot turns with the body's inclination
        target = np.array([
            cfg.ankle_kp * roll + cfg.ankle_kd_s * w[0],
            cfg.ankle_kp * pitch + cfg.ankle_kd_s * w[1],
        ])
        for k in range(2):
            loaded = contact[k] and readings.loaded[k]
            goal = np.clip(target, -cfg.max_foot_rot_rad, cfg.max_foot_rot_rad) if loaded else 0.0
            tc = cfg.ankle_filter_s if loaded else cfg.swing_leak_s
            rate = (goal - self.foot_rot[k]) / tc
            self.foot_rot[k] += rate * dt
            Rf = ref.foot_rot[k]
            ref.foot_rot[k] = Rf @ _rot_x(self.foot_rot[k, 0]) @ _rot_y(self.foot_rot[k, 1])
            ref.foot_omega_radps[k] += Rf @ np.array([rate[0], rate[1], 0.0])
        if contact[0] and contact[1] and readings.loaded.any():
            fd = share * f_total
            err = (fd[0] - fd[1]) - (readings.force_n[0, 2] - readings.force_n[1, 2])
            rate_z = cfg.force_gain_m_per_n_s * err - self.height_diff_m / cfg.force_leak_s
        else:
            rate_z = -self.height_diff_m / cfg.swing_leak_s
        new_z = float(np.clip(self.height_diff_m + rate_z * dt, -cfg.max_height_diff_m,
                              cfg.max_height_diff_m))
        rate_z = (new_z - self.height_diff_m) / dt
        self.height_diff_m = new_z
        ref.foot_pos_m[0, 2] -= 0.5 * new_z
        ref.foot_pos_m[1, 2] += 0.5 * new_z
        ref.foot_vel_mps[0, 2] -= 0.5 * rate_z
        ref.foot_vel_mps[1, 2] += 0.5 * rate_z
