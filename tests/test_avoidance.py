"""Whole-body collision avoidance (eqs. 11-12) and the self-collision criterion."""

from pathlib import Path

import numpy as np
import pytest

from optimizer.rollout import fill_reference, time_grid
from planner.footstep_plan import Foothold
from planner.mass_model import mass_model_from_robot
from planner.swing_parameters import SwingParameters
from planner.walking_pattern import MovementParams, StepParams, WalkingConfig, standing_state, traj
from robot.collision_model import CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import CONTROL_PERIOD_S, home_qpos
from scenes import load_scene, parse_scene, resolve_scene
from sim.episode import EpisodeOptions, run_episode

CONFIG = WalkingConfig()
DT = 0.0015
STEP_M = 0.4


def bar_scene(tmp_path: Path):
    return parse_scene(
        {
            "start": {"pose": [0, 0, 0]},
            "goal": {"pose": [1, 0, 0], "velocity": 0.3},
            "obstacles": [
                # 0.08 m: over a 0.1 m bar the level swing foot of this step would need more
                # ankle flexion than its range, where the law now stops the joint
                {"name": "bar", "shape": "box", "size": [0.05, 0.6, 0.08], "pos": [0.25, 0.0, 0.04]}
            ],
        },
        source="bar",
        folder=tmp_path,
    )


def swing_through_bar(avoidance: bool, tmp_path: Path):
    """A left step of 0.4 m whose swing reference (dz = 0.1 m) passes through a 0.08 m bar."""
    scene = bar_scene(tmp_path)
    model = load_pin_model()
    law = ControlLaw(
        ControlConfig(avoidance=avoidance), model, collision=CollisionModel(model, scene)
    )
    q = mj_to_pin_q(home_qpos())
    law.kinematics(q)
    feet = {
        f: Foothold(f, *law.data.oMf[law.sole_frames[i]].translation, 0.0)
        for i, f in enumerate(("left", "right"))
    }
    state = standing_state(0.0, law.com_m.copy(), feet, CONFIG)
    lf, rf = feet["left"], feet["right"]
    steps = [
        StepParams(
            Foothold("left", lf.x + STEP_M, lf.y, 0.0, 0.0),
            0.8,
            MovementParams.from_swing(SwingParameters(0.1, 0.0, 0.88)),
        ),
        StepParams(
            Foothold("right", rf.x + STEP_M, rf.y, 0.0, 0.0),
            0.8,
            MovementParams.from_swing(SwingParameters(0.03, 0.0, 0.88)),
        ),
    ]
    pattern = traj(state, steps, CONFIG, mass_model_from_robot())
    t = time_grid(pattern.t_start_s, pattern.t_end_s, DT)
    samples = pattern.sample(t[:-1])
    ref = TaskReference()
    checker = CollisionModel(model, scene)  # every left-leg pair, no activation cut
    mask = checker.pair_mask("env", "left")
    min_d = np.inf
    for i in range(t.size - 1):
        fill_reference(samples, i, ref)
        q = law.step(q, ref, t[i + 1] - t[i])
        law.kinematics(q)
        res = checker.compute(q, law.data, active_distance_m=1.0, pairs=mask, cull=False)
        min_d = min(min_d, float(res.distance_m.min()))
    law.kinematics(q)
    foot = law.data.oMf[law.sole_frames[0]].translation
    return min_d, float(np.linalg.norm(foot - [lf.x + STEP_M, lf.y, 0.0]))


def test_avoidance_keeps_the_leg_clear_and_still_lands_on_the_foothold(tmp_path):
    d_off, _ = swing_through_bar(False, tmp_path)
    d_on, landing = swing_through_bar(True, tmp_path)
    assert d_off < -0.01  # the reference alone drives the leg into the bar
    assert d_on >= 0.0
    assert landing < 0.005


def test_self_collision_criterion_moves_links_apart():
    model = load_pin_model()
    q = mj_to_pin_q(home_qpos())
    # right arm against the body (shoulder adduction), inside its margined range (the law
    # clamps joints there)
    q[7 + 17] = -0.01
    q[7 + 20] = -0.01
    q[7 + 16] = -0.3  # arms back, forearms toward the thighs / pelvis
    q[7 + 19] = -0.3
    rates = {}
    for k_self in (0.0, 0.01):
        law = ControlLaw(
            ControlConfig(
                k_self_collision=k_self,
                k_posture_per_s=0.0,
                k_joint_limit=0.0,
                k_angular_momentum=0.0,
            ),
            model,
            collision=CollisionModel(model),
        )
        law.kinematics(q)
        ref = TaskReference()  # hold every task where it is
        ref.com_pos_m[:] = law.com_m
        ref.torso_rot[:] = law.data.oMf[law.torso_frame].rotation
        for k, fid in enumerate(law.sole_frames):
            ref.foot_pos_m[k] = law.data.oMf[fid].translation
            ref.foot_rot[k] = law.data.oMf[fid].rotation
        v = law.velocity(q, ref, CONTROL_PERIOD_S).copy()
        res = law.distances
        assert res is not None and res.n_active > 0
        rates[k_self] = res.J_d @ v  # rate of change of each active self distance
    assert np.allclose(rates[0.0], 0.0, atol=1e-9)
    assert rates[0.01].min() > 0.0


@pytest.mark.episode
def test_mujoco_step_over_bar_collides_without_avoidance_only(tmp_path):
    scene = load_scene(resolve_scene("bar_step_over"))
    assert any(f.clearance_m for f in scene.footsteps)

    def run(avoidance):
        return run_episode(
            scene,
            EpisodeOptions(
                out_dir=tmp_path / str(avoidance),
                progress=False,
                record=False,
                optimizer=None,
                avoidance=avoidance,
            ),
        ).summary

    off, on = run(False), run(True)
    assert any(c["other_geom"] == "bar" for c in off["collisions"])
    assert on["collisions"] == [] and not on["fell"] and on["reached_goal"]
