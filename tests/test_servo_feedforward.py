"""The servo feed-forward: pinocchio's inverse dynamics against MuJoCo's, which joints get a
torque term, and that a leg follows its ideal angles closer with it."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import CONTROL_PERIOD_S, home_qpos, load_model
from sim.servo_feedforward import ServoFeedforward


@pytest.fixture(scope="module")
def models():
    return load_pin_model(), load_model()


def _random_state(mj_model, rng):
    """A posture near home in the air (no contact), joint rates and accelerations (seeded)."""
    qpos = home_qpos(mj_model).copy()
    qpos[2] += 1.0
    lo, hi = mj_model.jnt_range[1:, 0], mj_model.jnt_range[1:, 1]
    qpos[7:] = np.clip(qpos[7:] + rng.uniform(-0.3, 0.3, qpos.size - 7), lo + 0.05, hi - 0.05)
    qd = np.zeros(mj_model.nv)
    qd[6:] = rng.uniform(-2.0, 2.0, mj_model.nv - 6)
    qdd = np.zeros(mj_model.nv)
    qdd[6:] = rng.uniform(-30.0, 30.0, mj_model.nv - 6)
    return qpos, qd, qdd


def test_pinocchio_inverse_dynamics_matches_mujoco_on_the_moving_joints(models):
    """RNEA with the base unaccelerated and at rest equals MuJoCo's mj_inverse (armature
    included; joint damping and friction loss switched off in a copy of the model) on the
    joints that get the torque term: 1e-6 Nm relative."""
    pin_model, mj_model = models
    m = load_model()
    m.dof_damping[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    d = mujoco.MjData(m)
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S)
    joints = np.concatenate([ff.free_joints, *ff.leg_joints])
    assert joints.size == 6 + 2 + 2 * 7  # arms, head, two 7-DoF legs
    rng = np.random.default_rng(3)
    import pinocchio as pin

    pdata = pin_model.createData()
    for _ in range(5):
        qpos, qd, qdd = _random_state(m, rng)
        d.qpos[:], d.qvel[:], d.qacc[:] = qpos, qd, qdd
        mujoco.mj_inverse(m, d)
        assert d.ncon == 0
        tau = pin.rnea(pin_model, pdata, mj_to_pin_q(qpos), qd, qdd)
        expected = d.qfrc_inverse[6 + joints]
        np.testing.assert_allclose(tau[6 + joints], expected, rtol=1e-6, atol=1e-6)


def test_the_torque_term_is_on_the_swing_leg_arms_and_head_only(models):
    """Targets with the torque term minus those without: tau/kp on the swing leg, arms and
    head, exactly zero on the stance leg and the pelvis joints; none at all in double
    support for the legs."""
    pin_model, mj_model = models
    rng = np.random.default_rng(5)
    qpos, qd0, qdd = _random_state(mj_model, rng)
    q = mj_to_pin_q(qpos)
    qd1 = qd0 + qdd * CONTROL_PERIOD_S
    for swing in (-1, 0, 1):
        with_t = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, torque=True)
        without = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, torque=False)
        for v in (qd0, qd1):  # the second call sees qdd
            a = with_t.targets(q, v, swing).copy()
            b = without.targets(q, v, swing).copy()
        moving = set(with_t.free_joints) | (set(with_t.leg_joints[swing]) if swing >= 0 else set())
        diff = a - b
        for j in range(mj_model.nu):
            if j in moving:
                assert diff[j] == pytest.approx(with_t.torque_nm[j] * with_t.inverse_kp[j])
                assert with_t.torque_nm[j] != 0.0
            else:
                assert diff[j] == 0.0, mj_model.actuator(j).name


def _track_leg(torque: bool) -> float:
    """RMS [rad] of the left leg's deviation from a 1.2 Hz hip/knee swing, the robot's base
    held in the air (its pose reset every physics step), driven by the servo targets."""
    pin_model, mj_model = load_pin_model(), load_model()
    d = mujoco.MjData(mj_model)
    qpos0 = home_qpos(mj_model).copy()
    qpos0[2] += 1.0
    d.qpos[:] = qpos0
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, torque=torque)
    names = ("left_hip_flexion", "left_knee")
    idx = np.array([mj_model.joint(n).id - 1 for n in names])  # actuated index
    amp = np.array([0.3, 0.3])  # [rad]: the hip about home, the knee bent further
    bend = np.array([0.0, 0.3])  # [rad] (inside the ranges: the targets are not clipped)
    n_sub = round(CONTROL_PERIOD_S / mj_model.opt.timestep)
    err2, n = 0.0, 0
    q_ideal = qpos0.copy()
    v_ideal = np.zeros(mj_model.nv)
    w = 2 * math.pi * 1.2
    for k in range(int(2.0 / CONTROL_PERIOD_S)):
        t = k * CONTROL_PERIOD_S
        q_ideal[7 + idx] = qpos0[7 + idx] + amp * np.sin(w * t) + bend
        v_ideal[6 + idx] = amp * w * np.cos(w * t)
        d.ctrl[:] = ff.targets(mj_to_pin_q(q_ideal), v_ideal, 0)
        for _ in range(n_sub):
            d.qpos[:7], d.qvel[:6] = qpos0[:7], 0.0
            mujoco.mj_step(mj_model, d)
        if t > 0.5:
            e = d.qpos[7 + idx] - q_ideal[7 + idx]
            err2 += float(e @ e)
            n += 1
    return math.sqrt(err2 / n)


def test_a_swinging_leg_follows_closer_with_the_torque_term():
    """A free leg swung at 1.2 Hz: with the torque term its RMS deviation is at most 0.6 times
    that without (measured: 0.0029 rad against 0.0064 rad)."""
    with_t, without = _track_leg(True), _track_leg(False)
    assert with_t < 0.6 * without, (with_t, without)


@pytest.mark.episode
def test_the_episode_option_switches_the_torque_term(tmp_path, brief_flat_summary):
    """EpisodeOptions.servo_torque_feedforward reaches the controller: the same 3 s of flat
    walking lands its feet differently with and without it."""
    errors = {
        on: brief_flat_summary(tmp_path / str(on), servo_torque_feedforward=on)["metrics"][
            "foothold_error_m_mean"
        ]
        for on in (True, False)
    }
    assert errors[True] != errors[False]
