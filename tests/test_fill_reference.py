"""optimizer.rollout.fill_reference: a pattern sample into the law's TaskReference."""

from types import SimpleNamespace

import numpy as np

from optimizer.rollout import fill_reference
from robot.control_law import TaskReference, rot_y, rot_z


def samples(n: int, rng: np.random.Generator) -> SimpleNamespace:
    yaw = rng.uniform(-3.5, 3.5, (n, 2))
    yaw[:4] = 0.0  # exact zeros: the rotations' signed zeros must match too
    yaw[4:6] = -0.0
    pitch = np.where(rng.random((n, 2)) < 0.5, 0.0, rng.uniform(-1.0, 1.0, (n, 2)))
    pitch[:4, 0] = (5e-324, -5e-324, 1e-310, -0.0)  # denormal products and a negative zero
    yaw[8:12, 1] = (2.0, -2.0, 3.0, -3.0)  # |cos yaw| < 1: c sin(denormal) underflows to 0
    pitch[8:12, 1] = 5e-324
    return SimpleNamespace(
        com_pos_m=rng.normal(size=(n, 3)),
        com_vel_mps=rng.normal(size=(n, 3)),
        torso_yaw_rad=np.r_[0.0, rng.uniform(-3.5, 3.5, n - 1)],
        torso_yaw_rate_radps=rng.normal(size=n),
        foot_pos_m=rng.normal(size=(n, 2, 3)),
        foot_vel_mps=rng.normal(size=(n, 2, 3)),
        foot_yaw_rad=yaw,
        foot_pitch_rad=pitch,
        foot_pitch_rate_radps=rng.normal(size=(n, 2)),
        foot_yaw_rate_radps=rng.normal(size=(n, 2)),
        toe_rad=rng.normal(size=(n, 2)),
        toe_rate_radps=rng.normal(size=(n, 2)),
        swing_foot=rng.integers(-1, 2, n),
        swing_phase=rng.random(n),
        swing_duration_s=rng.random(n),
        cop_m=rng.normal(size=(n, 2)),
    )


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))


def test_the_rotations_are_rz_ry_to_the_bit():
    s = samples(400, np.random.default_rng(0))
    ref = TaskReference()
    for i in range(400):
        fill_reference(s, i, ref)
        assert same_bits(ref.torso_rot, rot_z(s.torso_yaw_rad[i]))
        for k in range(2):
            yaw, pitch = s.foot_yaw_rad[i, k], s.foot_pitch_rad[i, k]
            expected = rot_z(yaw) if pitch == 0.0 else rot_z(yaw) @ rot_y(pitch)
            assert same_bits(ref.foot_rot[k], expected), (i, k, yaw, pitch)
        assert ref.swing == s.swing_foot[i] and np.array_equal(ref.cop_m, s.cop_m[i])
        omega = ref.foot_omega_radps
        assert np.allclose(omega[:, 2], s.foot_yaw_rate_radps[i])
        assert np.allclose(np.hypot(omega[:, 0], omega[:, 1]), np.abs(s.foot_pitch_rate_radps[i]))
