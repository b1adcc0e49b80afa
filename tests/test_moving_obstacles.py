"""Moving obstacles: MuJoCo's mocap bodies, the controller's and the prediction's collision
models and the planner follow pos + v t (the planner and prediction as snapshots)."""

from __future__ import annotations

import pathlib

import mujoco
import numpy as np
import pytest

from optimizer.step_optimizer import StepOptimizerConfig
from planner.astar_footsteps import AStarFootsteps
from robot.collision_model import CollisionModel
from robot.kinematics import load_pin_model
from robot.model import CONTROL_PERIOD_S
from scenes import load_scene, parse_scene, resolve_scene, scenes_dir
from sim.episode import EpisodeOptions, run_episode
from sim.scene_builder import ObstacleMotion, compile_scene, reset


def moving_scene():
    data = {
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"pose": [3.0, 0.0, 0.0], "velocity": 0.3},
        "obstacles": [
            {
                "name": "cart",
                "shape": "box",
                "size": [0.3, 0.3, 0.4],
                "pos": [1.5, -0.55, 0.2],
                "yaw": 0.3,
                "velocity": [0.1, 0.14],
            },
            {"name": "post", "shape": "cylinder", "radius": 0.1, "length": 1.0, "pos": [2, 1, 0.5]},
            {
                "name": "rock",
                "shape": "mesh",
                "file": "meshes/rock.stl",
                "pos": [2.5, -1.0, 0.0],
                "velocity": [-0.2, 0.0],
            },
        ],
    }
    return parse_scene(data, source="moving.toml", folder=scenes_dir())


def geom(sm, name):
    return mujoco.mj_name2id(sm.model, mujoco.mjtObj.mjOBJ_GEOM, name)


def test_mocap_and_collision_model_follow_pos_plus_v_t():
    scene = moving_scene()
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    cm = CollisionModel(load_pin_model(), scene)
    motion = ObstacleMotion(sm, data)
    assert motion.active and [o.name for o in motion.moving] == ["cart", "rock"]
    rock_xpos0 = data.geom_xpos[geom(sm, "rock")].copy()
    post_xpos0 = data.geom_xpos[geom(sm, "post")].copy()
    n_sub = int(round(CONTROL_PERIOD_S / sm.model.opt.timestep))
    n_ticks = 300
    for _ in range(n_ticks):  # as the episode does: move, then the tick's physics steps
        motion.move(data, data.time, (cm,))
        for _ in range(n_sub):
            mujoco.mj_step(sm.model, data)
    t = (n_ticks - 1) * CONTROL_PERIOD_S  # the last tick's start
    assert data.time == pytest.approx(n_ticks * CONTROL_PERIOD_S)
    for name in ("cart", "rock"):
        o = scene.obstacle(name)
        expected = np.array(o.pos) + np.array([*o.velocity, 0.0]) * t
        assert np.allclose(expected, o.pos_at(t), atol=1e-12)
        body = sm.model.geom_bodyid[geom(sm, name)]
        mocap = sm.model.body_mocapid[body]
        # the mesh's body sits at the origin (its vertices are in world coordinates)
        base = np.array(o.pos) if o.shape != "mesh" else np.zeros(3)
        np.testing.assert_allclose(data.mocap_pos[mocap], base + expected - o.pos, atol=1e-12)
        placement = cm.geom_model.geometryObjects[cm.geom_model.getGeometryId(name)].placement
        np.testing.assert_allclose(placement.translation, expected, atol=1e-12)
    # MuJoCo's geometry (what the collision monitor reads) agrees with the collision model
    cart = cm.geom_model.geometryObjects[cm.geom_model.getGeometryId("cart")].placement
    np.testing.assert_allclose(data.geom_xpos[geom(sm, "cart")], cart.translation, atol=1e-9)
    R = data.geom_xmat[geom(sm, "cart")].reshape(3, 3)
    np.testing.assert_allclose(R, cart.rotation, atol=1e-9)
    rock = scene.obstacle("rock")
    shift = np.array([*rock.velocity, 0.0]) * t
    np.testing.assert_allclose(data.geom_xpos[geom(sm, "rock")], rock_xpos0 + shift, atol=1e-9)
    np.testing.assert_allclose(data.geom_xpos[geom(sm, "post")], post_xpos0, atol=0)  # static
    # the planner's snapshot: moved copies of the moving obstacles, the static ones as they are
    snap = motion.snapshot(t)
    assert snap[1] is scene.obstacles[1]
    assert snap[0].pos == pytest.approx(scene.obstacle("cart").pos_at(t), abs=1e-12)
    np.testing.assert_allclose(snap[2].vertices_world(), rock.vertices_world() + shift, atol=1e-12)


def test_static_scene_has_no_motion():
    scene = load_scene(resolve_scene("clutter"))
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    motion = ObstacleMotion(sm, data)
    assert not motion.active
    before = data.mocap_pos.copy()
    motion.move(data, 5.0, ())
    np.testing.assert_array_equal(data.mocap_pos, before)


@pytest.mark.episode
def test_episode_moves_obstacles_every_tick_and_plans_on_snapshots(tmp_path, monkeypatch):
    moves: list[tuple[float, tuple[int, ...]]] = []
    snapshots: list[tuple] = []
    original_move = ObstacleMotion.move
    original_update = AStarFootsteps.update_obstacles

    def move(self, data, t_s, collision_models=()):
        moves.append((t_s, tuple(id(m) for m in collision_models)))
        original_move(self, data, t_s, collision_models)

    def update(self, obstacles):
        snapshots.append((len(moves), tuple(obstacles)))
        original_update(self, obstacles)

    monkeypatch.setattr(ObstacleMotion, "move", move)
    monkeypatch.setattr(AStarFootsteps, "update_obstacles", update)
    scene = load_scene(resolve_scene("moving_obstacle"))
    options = EpisodeOptions(
        out_dir=pathlib.Path(tmp_path),
        progress=False,
        record=False,
        time_limit_s=2.5,
        optimizer=StepOptimizerConfig(deterministic=True, max_integrations=4),
    )
    s = run_episode(scene, options).summary
    assert s["stop_reason"] == "time_limit" and s["commands_applied"] == []
    controller = moves[-1][1]  # the last call is a tick's
    ticks = [t for t, models in moves if models == controller]
    n_ticks = round(s["sim_time_s"] / CONTROL_PERIOD_S)
    assert len(ticks) == n_ticks
    np.testing.assert_allclose(ticks, np.arange(n_ticks) * CONTROL_PERIOD_S, atol=1e-9)
    # before every step's planning: the planner's snapshot, then the prediction's model, both
    # at that moment's positions
    assert len(snapshots) >= 2
    cart = scene.obstacle("cart")
    for n_moves, obstacles in snapshots:
        t_plan, models = moves[n_moves]
        assert models != controller and len(models) == 1
        assert obstacles[0].pos == pytest.approx(cart.pos_at(t_plan), abs=1e-12)
    assert snapshots[-1][1][0].pos[1] > cart.pos[1] + 0.1  # it did move
