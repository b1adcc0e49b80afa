"""The stabiliser's tick (sim/stabilizer.py with sim/stabilizer_kernel.py's feet_loops) is
its Python scalar formulation to the bit: the reference it writes and its state, over tick
sequences with each foot loaded or not, double and single support, strong leans (the ZMP
shift's limit) and the height difference at its limit."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin

from robot.control_law import TaskReference
from sim.sensors import SensorReadings
from sim.stabilizer import Stabilizer, StabilizerConfig
from sim.stabilizer_kernel import turn_foot
from sim.support_share import right_share


class _PythonStabilizer:
    """Stabilizer.update as Python scalar code computed it before feet_loops."""

    def __init__(self, config: StabilizerConfig, dt_s: float):
        self.config, self.dt_s = config, dt_s
        self.foot_rot = np.zeros((2, 2))
        self.height_diff_m = 0.0

    def update(self, ref, samples, i, readings):
        cfg, dt = self.config, self.dt_s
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
        px, py = float(samples.cop_m[i, 0]) + dpx, float(samples.cop_m[i, 1]) + dpy
        ref.cop_m[0], ref.cop_m[1] = px, py
        contact_l, contact_r = bool(samples.in_contact[i, 0]), bool(samples.in_contact[i, 1])
        lim = cfg.max_foot_rot_rad
        t_roll = min(lim, max(-lim, cfg.ankle_kp * roll + cfg.ankle_kd_s * wx))
        t_pitch = min(lim, max(-lim, cfg.ankle_kp * pitch + cfg.ankle_kd_s * wy))
        for k, contact in ((0, contact_l), (1, contact_r)):
            if contact and bool(readings.loaded[k]):
                g_roll, g_pitch, tc = t_roll, t_pitch, cfg.ankle_filter_s
            else:
                g_roll, g_pitch, tc = 0.0, 0.0, cfg.swing_leak_s
            fr = self.foot_rot[k]
            rate_roll = (g_roll - fr[0]) / tc
            rate_pitch = (g_pitch - fr[1]) / tc
            fr[0] += rate_roll * dt
            fr[1] += rate_pitch * dt
            if fr[0] != 0.0 or fr[1] != 0.0:
                turn_foot(ref.foot_rot[k], ref.foot_omega_radps[k], fr[0], fr[1],
                          rate_roll, rate_pitch)  # fmt: skip
        if contact_l and contact_r and (readings.loaded[0] or readings.loaded[1]):
            ax, ay = float(ref.foot_pos_m[0, 0]), float(ref.foot_pos_m[0, 1])
            bx, by = float(ref.foot_pos_m[1, 0]) - ax, float(ref.foot_pos_m[1, 1]) - ay
            alpha = right_share.py_func(px, py, ax, ay, bx, by)  # the Python function
            fl, frt = float(readings.force_n[0, 2]), float(readings.force_n[1, 2])
            err = (fl + frt) * (1.0 - 2.0 * alpha) - (fl - frt)
            rate_z = cfg.force_gain_m_per_n_s * err - self.height_diff_m / cfg.force_leak_s
        else:
            rate_z = -self.height_diff_m / cfg.swing_leak_s
        lim_z = cfg.max_height_diff_m
        new_z = min(lim_z, max(-lim_z, self.height_diff_m + rate_z * dt))
        rate_z = (new_z - self.height_diff_m) / dt
        self.height_diff_m = new_z
        if new_z != 0.0:
            ref.foot_pos_m[0, 2] -= 0.5 * new_z
            ref.foot_pos_m[1, 2] += 0.5 * new_z
            ref.foot_vel_mps[0, 2] -= 0.5 * rate_z
            ref.foot_vel_mps[1, 2] += 0.5 * rate_z


def _reference(rng) -> TaskReference:
    ref = TaskReference()
    ref.foot_pos_m[:] = [[0.0, 0.1, 0.0], [0.05, -0.1, 0.0]] + rng.normal(0, 0.02, (2, 3))
    for k in range(2):
        ref.foot_rot[k] = pin.exp3(np.array([0.0, 0.0, rng.uniform(-0.5, 0.5)]))
    ref.vel[:] = rng.normal(0, 0.1, 18)
    return ref


def test_a_tick_sequence_is_the_python_formulations_to_the_bit():
    config = StabilizerConfig(ankle_kp=0.3)  # the ankle strategy's proportional part on too
    dt = 0.0015
    compiled = Stabilizer(config, masses=None, dt_s=dt)
    python = _PythonStabilizer(config, dt)
    rng = np.random.default_rng(17)
    n = 400
    contact = np.ones((n, 2), bool)
    contact[100:200, 0] = False  # left swing
    contact[250:330, 1] = False  # right swing
    samples = SimpleNamespace(cop_m=rng.normal(0, 0.05, (n, 2)), in_contact=contact)
    clamped_shift = clamped_height = 0
    for i in range(n):
        readings = SensorReadings()
        lean = 0.3 if i % 50 < 5 else 0.03  # now and then beyond the ZMP shift's limit
        readings.torso_rot[:] = pin.exp3(rng.normal(0, lean, 3))
        readings.gyro_radps[:] = rng.normal(0, 0.3, 3)
        readings.loaded[:] = rng.uniform(size=2) < 0.8
        readings.force_n[:, 2] = rng.uniform(0, 600.0, 2)
        if i >= 340:  # then a large force difference, both feet down: the height's limit
            readings.loaded[:] = True
            readings.force_n[:, 2] = (3000.0, 0.0)
        seed = rng.integers(1 << 30)
        want, got = _reference(np.random.default_rng(seed)), _reference(np.random.default_rng(seed))
        python.update(want, samples, i, readings)
        compiled.update(i * dt, got, samples, i, readings)
        for name in ("pos", "rot", "vel", "cop_m"):
            assert np.array_equal(getattr(got, name), getattr(want, name)), (i, name)
        assert np.array_equal(compiled.foot_rot, python.foot_rot), i
        assert compiled.height_diff_m == python.height_diff_m, i
        clamped_shift += np.hypot(*compiled.zmp_shift_m) >= config.max_zmp_shift_m - 1e-12
        clamped_height += abs(compiled.height_diff_m) == config.max_height_diff_m
    assert clamped_shift > 5 and clamped_height > 5, (clamped_shift, clamped_height)


def test_the_warm_up_compiles_what_the_ticks_call():
    """After a Stabilizer is made, its ticks compile (or load) no other specialisation of
    feet_loops: the warm-up used the argument types of update()'s calls."""
    from sim.stabilizer_kernel import feet_loops

    stabilizer = Stabilizer(StabilizerConfig(), masses=None)
    compiled = len(feet_loops.signatures)
    samples = SimpleNamespace(cop_m=np.zeros((3, 2)), in_contact=np.ones((3, 2), bool))
    for i in range(3):
        stabilizer.update(0.0015 * i, TaskReference(), samples, i, SensorReadings())
    assert len(feet_loops.signatures) == compiled
