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


def test_the_supported_torque_balances_the_base_in_mujoco(models):
    """The contact-consistent torque of the joints that carry the robot, against MuJoCo: with
    contacts off, mj_inverse's generalised force less that of the sole wrenches
    (mj_applyFT at the sole frames) is zero on the floating base (the wrenches carry it)
    and equals the term on every joint, in single support on each foot and in double
    support (1e-6 relative). The base is at rest (its acceleration is then the same in
    both conventions) and accelerating."""
    import pinocchio as pin

    pin_model, mj_model = models
    m = load_model()
    m.dof_damping[:] = 0.0
    m.dof_frictionloss[:] = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    pdata = pin_model.createData()
    rng = np.random.default_rng(7)
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S)
    for swing in (0, 1, -1):
        qpos, qd, qdd = _random_state(m, rng)
        qdd[:6] = rng.uniform(-2.0, 2.0, 6)  # the base accelerates (at rest)
        q = mj_to_pin_q(qpos)
        tau = ff.support_torque(q, qd, qdd, swing)
        d.qpos[:], d.qvel[:] = qpos, qd
        rot = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().toRotationMatrix()
        d.qacc[:] = qdd
        d.qacc[:3] = rot @ qdd[:3]  # MuJoCo's root acceleration is in the world frame
        mujoco.mj_inverse(m, d)
        pin.framesForwardKinematics(pin_model, pdata, q)
        ext = np.zeros(m.nv)
        for k, side in enumerate(("left", "right")):
            wrench = ff.contact_wrench[6 * k : 6 * k + 6]
            if swing == k:
                assert not wrench.any()  # the swing sole carries nothing
                continue
            sole = pdata.oMf[pin_model.getFrameId(f"{side}_sole")]
            body = m.site_bodyid[m.site(f"{side}_sole").id]
            mujoco.mj_applyFT(
                m,
                d,
                sole.rotation @ wrench[:3],
                sole.rotation @ wrench[3:],
                sole.translation,
                body,
                ext,
            )
        residual = d.qfrc_inverse - ext
        scale = np.abs(d.qfrc_inverse).max()
        np.testing.assert_allclose(residual[:6], 0.0, atol=1e-6 * scale)
        np.testing.assert_allclose(tau, residual[6:], rtol=1e-6, atol=1e-6 * scale)


def test_support_shares_follow_the_upper_body_between_the_soles():
    from sim.servo_feedforward import MIN_SUPPORT_SHARE, support_shares

    left, right = np.array([0.0, 0.1]), np.array([0.4, -0.1])
    assert support_shares([0.2, 0.0], left, right) == pytest.approx((0.5, 0.5))
    assert support_shares([0.1, 0.05], left, right) == pytest.approx((0.75, 0.25))
    assert support_shares([-1.0, 0.0], left, right) == pytest.approx(
        (1.0 - MIN_SUPPORT_SHARE, MIN_SUPPORT_SHARE)
    )
    assert support_shares([0.0, 0.0], left, left) == pytest.approx((0.5, 0.5))


def test_the_torque_term_by_joint_group(models):
    """Targets with the torque term minus those without are tau/kp on every joint: the
    subtree torque on the swing leg, arms and head, the supported torque on the stance
    leg(s) and the pelvis (`support_torque`); without the supported part, exactly zero on
    the stance leg and the pelvis joints (and on both legs in double support)."""
    pin_model, mj_model = models
    rng = np.random.default_rng(5)
    qpos, qd0, qdd = _random_state(mj_model, rng)
    q = mj_to_pin_q(qpos)
    qd1 = qd0 + qdd * CONTROL_PERIOD_S
    for swing in (-1, 0, 1):
        for support in (True, False):
            with_t = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, support=support)
            without = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, torque=False)
            for v in (qd0, qd1):  # the second call sees qdd
                a = with_t.targets(q, v, swing).copy()
                b = without.targets(q, v, swing).copy()
            moving = set(with_t.free_joints)
            if swing >= 0:
                moving |= set(with_t.leg_joints[swing])
            carrying = set(np.flatnonzero(with_t.support_masks[swing]))
            assert not moving & carrying and len(moving | carrying) == mj_model.nu
            diff = a - b
            for j in range(mj_model.nu):
                name = mj_model.actuator(j).name
                assert diff[j] == pytest.approx(with_t.torque_nm[j] * with_t.inverse_kp[j])
                if j in moving:
                    assert with_t.torque_nm[j] != 0.0, name
                elif support:
                    assert with_t.torque_nm[j] != 0.0, name
                else:
                    assert diff[j] == 0.0, name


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


def test_double_support_load_follows_the_desired_cop(models):
    """In double support the sole under the desired centre of pressure carries nearly all
    the weight (the vertical forces of the split, in the soles' frames, near level)."""
    import pinocchio as pin

    pin_model, mj_model = models
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S)
    qpos = home_qpos(mj_model).copy()
    q = mj_to_pin_q(qpos)
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, q)
    soles = [data.oMf[pin_model.getFrameId(f"{s}_sole")].translation[:2] for s in ("left", "right")]
    zero = np.zeros(pin_model.nv)
    for k in (0, 1):
        ff.support_torque(q, zero, zero, -1, soles[k])
        fz = ff.contact_wrench[[2, 8]]
        assert fz[k] > 0.9 * fz.sum() > 0.0, fz
    ff.support_torque(q, zero, zero, -1, 0.5 * (soles[0] + soles[1]))
    fz = ff.contact_wrench[[2, 8]]
    assert fz[0] == pytest.approx(fz[1], rel=0.05)


def _numpy_support_torque(model, q, v, a, swing, cop_xy):
    """The supported torque as numpy computed it before `sim/servo_feedforward_kernel.py`."""
    import pinocchio as pin
    from scipy.linalg.lapack import dgesv

    from sim.servo_feedforward import support_shares

    data = model.createData()
    tau = pin.rnea(model, data, q, v, a)
    pin.computeJointJacobians(model, data, q)
    wrench = np.zeros(12)
    soles = [model.getFrameId(f"{side}_sole") for side in ("left", "right")]
    if swing >= 0:
        stance = 1 - swing
        jac = pin.getFrameJacobian(model, data, soles[stance], pin.LOCAL)
        f = dgesv(jac[:, :6].T, tau[:6])[2]
        wrench[6 * stance : 6 * stance + 6] = f
        return tau[6:] - jac[:, 6:].T @ f, wrench
    jl = pin.getFrameJacobian(model, data, soles[0], pin.LOCAL)
    jr = pin.getFrameJacobian(model, data, soles[1], pin.LOCAL)
    for fid in soles:
        pin.updateFramePlacement(model, data, fid)
    xy = [data.oMf[f].translation[:2] for f in soles]
    left, right = support_shares(q[:2] if cop_xy is None else cop_xy, *xy)
    base = np.vstack([jl[:, :6], jr[:, :6]])
    w = np.r_[np.full(6, left), np.full(6, right)]
    y = dgesv(base.T @ (w[:, None] * base), tau[:6])[2]
    f = w * (base @ y)
    return tau[6:] - jl[:, 6:].T @ f[:6] - jr[:, 6:].T @ f[6:], f


def test_the_compiled_supported_torque_is_numpys_to_the_bit(models):
    """`support_torque`'s compiled arithmetic against its numpy formulation: the same
    torques and sole wrenches to the bit, on each foot and in double support."""
    pin_model, mj_model = models
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S)
    rng = np.random.default_rng(12)
    for n in range(60):
        qpos, qd, qdd = _random_state(mj_model, rng)
        qdd[:6] = rng.uniform(-2.0, 2.0, 6)
        q = mj_to_pin_q(qpos)
        swing = (0, 1, -1)[n % 3]
        cop = None if n % 2 else rng.uniform(-0.2, 0.2, 2)
        tau = ff.support_torque(q, qd, qdd, swing, cop)
        expected, wrench = _numpy_support_torque(pin_model, q, qd, qdd, swing, cop)
        assert np.array_equal(tau, expected), (n, swing)
        assert np.array_equal(ff.contact_wrench, wrench), (n, swing)


class _NumpyTargets:
    """`ServoFeedforward.targets` as numpy computed it before its compiled arithmetic
    (`sim/servo_feedforward_kernel.py`), with the same supported torque."""

    def __init__(self, ff: ServoFeedforward):
        self.ff = ff
        self.v_prev = np.zeros(ff._model.nv)
        self.a = np.zeros(ff._model.nv)
        self.started = False

    def __call__(self, q, v, swing, cop_xy):
        import pinocchio as pin

        ff = self.ff
        ctrl = np.multiply(v[6:], ff.velocity_gain_s)
        ctrl += q[7:]
        if self.started:
            np.subtract(v, self.v_prev, out=self.a)
            self.a /= ff.dt_s
        self.started = True
        self.v_prev[:] = v
        held = np.zeros(ff._model.nv)
        held[6:] = self.a[6:]
        tau = pin.rnea(ff._model, ff._model.createData(), q, v, held)
        torque = tau[6:] * ff._masks[swing]
        torque += ff.support_torque(q, v, self.a, swing, cop_xy) * ff.support_masks[swing]
        ctrl += torque * ff.inverse_kp
        return ctrl


def test_the_compiled_targets_are_numpys_to_the_bit(models):
    """The servo targets of a sequence of ideal states (each foot swinging, double support,
    with and without a desired CoP) equal the numpy formulation's to the bit; so does the
    velocity term alone without the torque term."""
    pin_model, mj_model = models
    ff = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S)
    velocity_only = ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S, torque=False)
    reference = _NumpyTargets(ServoFeedforward(pin_model, mj_model, CONTROL_PERIOD_S))
    rng = np.random.default_rng(21)
    for n in range(45):
        qpos, qd, _ = _random_state(mj_model, rng)
        q = mj_to_pin_q(qpos)
        swing = (0, 1, -1)[(n // 5) % 3]
        cop = None if n % 2 else rng.uniform(-0.2, 0.2, 2)
        expected = reference(q, qd, swing, cop)
        assert np.array_equal(ff.targets(q, qd, swing, cop), expected), n
        assert np.array_equal(ff.contact_wrench, reference.ff.contact_wrench), n
        plain = np.multiply(qd[6:], ff.velocity_gain_s) + q[7:]
        assert np.array_equal(velocity_only.targets(q, qd, swing, cop), plain), n
