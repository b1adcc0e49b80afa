"""The compiled control law (robot/control_law_kernel.py) gives the numpy law's results to
the bit (tests/law_reference.py): over whole rollouts of steps over a bar beside a post (self,
body and swing-leg pairs active, the offset's implicit step coupled), of long steps that
clamp joints at their limits, at the prediction's 9 ms and the controller's 1.5 ms, and over
random states."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from home_stance import home_footholds
from law_reference import NumpyControlLaw

from optimizer.cost import rollout_cost_sums
from optimizer.prediction import Predictor
from optimizer.rollout import rollout
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.swing_parameters import SwingParameters
from planner.walking_pattern import (
    MovementParams,
    StepParams,
    WalkingConfig,
    standing_state,
    traj,
)
from robot.broadphase_kernel import close_pairs
from robot.collision_model import CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.control_law_kernel import advance_offset, velocity_kernel
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import home_qpos
from scenes import parse_scene

BAR = {"name": "bar", "shape": "box", "size": [0.04, 0.4, 0.08], "pos": [0.30, 0.0, 0.04]}
POST = {"name": "post", "shape": "box", "size": [0.1, 0.1, 1.6], "pos": [0.15, 0.34, 0.8]}
#: What a call leaves behind that callers read (ControlLaw's docstring).
OUTPUTS = ("v", "J", "xd", "grad_h", "error", "offset", "offset_rate", "implicit", "v_prev",
           "com_m")  # fmt: skip
SCALARS = ("h_coll", "min_env_distance_m", "min_self_distance_m", "implicit_coupling",
           "n_clamped")  # fmt: skip
CLAMP = ("clamped", "gain", "v_clamped", "g_free", "n_clamped")
KERNELS = (velocity_kernel, close_pairs, rollout_cost_sums, advance_offset)


@pytest.fixture(scope="module")
def model():
    return load_pin_model()


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return parse_scene(
        {
            "start": {"pose": [-1.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": [BAR, POST],
        },
        source="t",
        folder=tmp_path_factory.mktemp("scene"),
    )


def laws(model, scene, config=None):
    config = ControlConfig() if config is None else config
    return [cls(config, model, collision=CollisionModel(model, scene))
            for cls in (ControlLaw, NumpyControlLaw)]  # fmt: skip


def assert_same_state(a: ControlLaw, b: ControlLaw, where: str) -> None:
    for name in OUTPUTS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), (where, name)
        assert np.array_equal(np.signbit(getattr(a, name)), np.signbit(getattr(b, name)))
    for name in SCALARS:
        assert getattr(a, name) == getattr(b, name), (where, name)
    t, u = a.tracked_reference, b.tracked_reference
    for name in ("pos", "rot", "vel"):
        assert np.array_equal(getattr(t, name), getattr(u, name)), (where, name)
    for name in CLAMP:
        assert np.array_equal(getattr(a.limits, name), getattr(b.limits, name)), (where, name)
    if a.limits.n_clamped:
        assert np.array_equal(a.limits.J_free, b.limits.J_free), where


def step_pattern(law, step_m: float, dz_m: float, duration_s: float = 0.8):
    """The pattern of a left step of step_m over the bar from home, then a right one."""
    q0, feet = home_footholds(law)
    cfg = WalkingConfig()
    state = dataclasses.replace(standing_state(0.0, law.com_m.copy(), feet, cfg), standing=False)
    movement = MovementParams.from_swing(SwingParameters(dz_m, 0.0, 0.86))
    lf, rf = feet["left"], feet["right"]
    steps = (
        StepParams(Foothold("left", lf.x + step_m, lf.y, 0.0, 0.0), duration_s, movement),
        StepParams(Foothold("right", rf.x + 2 * step_m, rf.y, 0.0, 0.0), duration_s, movement),
    )
    return q0, traj(state, steps, cfg, mass_model_from_robot(law.model))


class Recorder:
    """Compares the two laws after every velocity call of a rollout of the first."""

    def __init__(self, other: ControlLaw, law: ControlLaw, dt_s: float):
        self.other, self.law, self.dt_s, self.calls = other, law, dt_s, 0
        self.clamped = self.coupled = self.body = 0

    def before(self, i, q, ref):
        self.other.offset[:] = self.law.offset  # the rollout advances the first law only

    def after(self, i, q, ref, v, dt_s):
        self.other.velocity(q, ref, dt_s)
        assert_same_state(self.law, self.other, f"sample {i}")
        self.calls += 1
        self.clamped += self.law.n_clamped > 0
        self.coupled += self.law.implicit_coupling > 0 and ref.swing >= 0
        d = self.law.distances
        self.body += d is not None and bool(self.law.is_body_pair[d.pair_index].any())


@pytest.mark.parametrize("dt_s", [0.009, 0.0015])
@pytest.mark.parametrize("step_m, dz_m", [(0.45, 0.13), (0.75, 0.2)])
def test_rollouts_agree_to_the_bit(model, scene, dt_s, step_m, dz_m):
    law, reference = laws(model, scene)
    q0, pattern = step_pattern(law, step_m, dz_m)
    rec = Recorder(reference, law, dt_s)
    out = rollout(law, q0, pattern, dt_s, observer=rec, reset=True)
    assert out.singular_at is None and rec.calls == out.v.shape[0]
    assert rec.body > 0, "the post's upper-body pairs never came close"
    assert rec.coupled > 0, "no swing-leg pair coupled the offset's implicit step"
    if step_m > 0.7:
        assert rec.clamped > 0, "the long step clamped no joint"


def test_random_states_agree_to_the_bit(model, scene):
    rng = np.random.default_rng(5)
    law, reference = laws(model, scene, ControlConfig(k_angular_momentum=0.1))
    q_home = mj_to_pin_q(home_qpos())
    ref = TaskReference()
    law.kinematics(q_home)
    feet = [p.copy() for p in law.sole_positions_m]
    clamped = 0
    for n in range(300):
        q = q_home.copy()
        q[:3] += rng.uniform(-0.05, 0.05, 3)
        q[3:7] = pin.Quaternion(pin.exp3(rng.uniform(-0.1, 0.1, 3))).coeffs()
        q[7:] += rng.uniform(-0.4, 0.4, q.size - 7)  # some joints beyond their margins
        ref.com_pos_m[:] = law.com_m + rng.uniform(-0.05, 0.05, 3)
        ref.foot_pos_m[:] = np.array(feet) + rng.uniform(-0.05, 0.05, (2, 3))
        ref.vel[:] = rng.uniform(-0.5, 0.5, 18)
        ref.rot[:] = [pin.exp3(rng.uniform(-0.2, 0.2, 3)) for _ in range(3)]
        ref.toe_rad[:] = rng.uniform(-0.2, 0.2, 2)
        ref.swing = int(rng.integers(-1, 2))
        ref.swing_phase = float(rng.uniform(0.0, 1.0))
        offset = rng.uniform(-0.01, 0.01, 6) if n % 3 else np.zeros(6)
        dt_s = float(rng.choice([0.0015, 0.009]))
        for other in (law, reference):
            other.offset[:] = offset
            other.velocity(q, ref, dt_s)
        assert_same_state(law, reference, f"state {n}")
        clamped += law.n_clamped > 1
    assert clamped > 30, "too few states clamped several joints"


def test_a_made_law_compiles_nothing_more(model, scene):
    """The first law of a process compiles the kernel (robot/control_law.py `_warm_kernel`),
    a collision model its cull's: rollouts with collisions, clamps and swings at both time
    steps add no signature."""
    law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
    predictor = Predictor(law)  # its cost compiles its kernel
    compiled = [len(k.signatures) for k in KERNELS]
    assert min(compiled) >= 1
    for step_m, dz_m in ((0.45, 0.13), (0.75, 0.2)):
        q0, pattern = step_pattern(law, step_m, dz_m)
        for dt_s in (0.009, 0.0015):
            rollout(law, q0, pattern, dt_s, reset=True)
        predictor.predict(q0, pattern)
    assert [len(k.signatures) for k in KERNELS] == compiled


def test_the_offsets_step_is_numpys_to_the_bit():
    """advance_offset(offset, rate, dt) is numpy's `offset += dt * rate` (ControlLaw.advance),
    bit for bit, at random offsets, rates and steps of all sizes (a fused multiply-add or
    (offset + rate) * dt would differ)."""
    rng = np.random.default_rng(15)
    for n in range(2000):
        offset = rng.standard_normal(6) * 10.0 ** rng.uniform(-6, 0)
        rate = rng.standard_normal(6) * 10.0 ** rng.uniform(-6, 1)
        dt = float(rng.choice([0.0015, 0.009, 0.0045])) * rng.uniform(0.1, 1.0)
        expected = offset.copy()
        expected += dt * rate
        advance_offset(offset, rate, dt)
        assert offset.tobytes() == expected.tobytes(), n
