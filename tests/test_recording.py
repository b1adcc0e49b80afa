"""The episode recording: every documented entity holds data, and the file is complete."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import trimesh
from rerun.chunk import RrdReader

from planner.footstep_plan import Foothold
from planner.swing_parameters import NOMINAL_DZ_M, SwingParameters
from robot.model import CONTROL_PERIOD_S
from scenes import load_scene, parse_scene, resolve_scene
from sim.recording import (
    SIM_TIME,
    EpisodeRecorder,
    quat_xyzw_from_mat,
    read_entities,
    read_rows,
    sole_rectangle,
)
from sim.recording_style import LEFT_RGB, RIGHT_RGB, STEP_OVER_RGB
from sim.scene_builder import compile_scene, reset

LOG_EVERY_S = 0.02
CONTROL_DT_S = CONTROL_PERIOD_S
N_TICKS = 400  # 0.6 s of sim time


@pytest.fixture(scope="module")
def paper_experiment():
    return compile_scene(load_scene(resolve_scene("paper_experiment")))


def _foothold(foot, x, y, z=0.0, yaw=0.0):
    return SimpleNamespace(foot=foot, x=x, y=y, z=z, yaw=yaw)


def _record_episode(sm, path: Path) -> tuple[Path, float]:
    """A short synthetic episode through every logging call; returns (file, duration)."""
    model = sm.model
    data = mujoco.MjData(model)
    reset(sm, data)
    substeps = round(CONTROL_DT_S / model.opt.timestep)
    left = data.site("lola/left_sole")
    right = data.site("lola/right_sole")
    rec = EpisodeRecorder(path, sm, log_every_s=LOG_EVERY_S, recording_id="test")
    rec.log_static()
    footholds = [
        _foothold("left", 0.0, 0.1),
        _foothold("right", 0.3, -0.1),
        _foothold("left", 0.6, 0.1),
    ]
    rec.log_footsteps(0.0, footholds, step_over=[False, True, False])
    times = np.linspace(0.0, 0.8, 41)
    com_plan = np.column_stack([0.3 * times, 0.02 * np.sin(times), np.full_like(times, 0.9)])
    foot_plan = np.column_stack([0.4 * times, np.full_like(times, 0.1), 0.05 * np.sin(times)])
    rec.log_plan(0.0, 0, times, com_plan, foot_plan, foot_plan * [1, -1, 1], com_plan[:, :2])
    t = 0.0
    for k in range(N_TICKS):
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        t = k * CONTROL_DT_S
        com = data.subtree_com[1]
        rec.log_robot(t, data)
        rec.log_tick(
            t,
            com=com,
            com_ref=com + 0.01,
            cop=com[:2],
            cop_ref=(com[0], com[1], 0.0),
            left_force=300.0,
            right_force=(1.0, 2.0, 310.0),
            left_sole=left.xpos,
            right_sole=right.xpos,
        )
    rec.log_collision(0.3, "left_foot", "low_bar", 0.004, (1.3, 0.0, 0.07))
    rec.log_step(0, 0.0, "left foot to (0.3, 0.1)", {"step_time_s": 0.8, "length_m": 0.3})
    rec.log_step(1, 0.8, "right foot over low_bar", {"step_time_s": 0.8, "length_m": 0.3})
    return rec.close(), t


DOCUMENTED_ENTITIES = (
    ["world", "world/floor", "world/footsteps", "world/collisions", "log/collisions", "log/steps"]
    + [f"world/plan/{w}" for w in ("com", "left_foot", "right_foot", "cop")]
    + [f"world/forces/{s}" for s in ("left", "right")]
    + [f"plots/com/{a}_{k}" for a in "xyz" for k in ("ref", "meas")]
    + [f"plots/cop/{a}_{k}" for a in "xy" for k in ("ref", "meas")]
    + ["plots/force/left_z", "plots/force/right_z", "plots/step/step_time_s", "plots/step/length_m"]
)


def test_every_documented_entity_holds_data(paper_experiment, tmp_path):
    sm = paper_experiment
    path, duration = _record_episode(sm, tmp_path / "run" / "recording.rrd")
    entities = read_entities(path)
    for entity in DOCUMENTED_ENTITIES:
        assert entity in entities, f"{entity} missing; recorded: {sorted(entities)}"
        assert entities[entity].rows > 0, entity
    for obstacle in sm.scene.obstacles:
        assert entities[f"world/obstacles/{obstacle.name}"].static
    for g in sm.robot_geom_ids:
        entity = entities[f"world/robot/{sm.geom_name(g)}"]
        assert entity.static and SIM_TIME in entity.timelines
    for what in ("com", "left_foot", "right_foot"):
        blocks = [e for e in entities if e.startswith(f"world/executed/{what}/")]
        assert blocks, what

    # one sample per log_every_s of sim time (the first at t = 0)
    expected = int(duration / LOG_EVERY_S) + 1
    for entity in ("plots/com/x_meas", "plots/cop/y_ref", "plots/force/left_z"):
        scalar_rows = entities[entity].rows - 1  # minus the static SeriesLines row
        assert scalar_rows == expected, entity
    assert entities["world/forces/left"].rows == expected
    assert entities["world/robot/torso"].rows == expected + 1  # + the static shape

    # timelines: sim_time everywhere temporal, step only on per-step data, no wall clock
    assert {"sim_time", "step"} <= entities["plots/step/length_m"].timelines
    assert {"sim_time", "step"} <= entities["world/plan/com"].timelines
    assert entities["plots/com/x_meas"].timelines == {"sim_time"}
    assert entities["log/collisions"].timelines == {"sim_time"}
    assert not any("log_time" in e.timelines for e in entities.values())


def test_scalar_values_and_robot_pose_read_back(paper_experiment, tmp_path):
    sm = paper_experiment
    model = sm.model
    data = mujoco.MjData(model)
    reset(sm, data)
    # tilt and turn the root so that geom_xmat is far from symmetric
    data.qpos[3:7] = [np.cos(0.4), np.sin(0.4) * 0.6, 0.0, np.sin(0.4) * 0.8]
    mujoco.mj_forward(model, data)
    rec = EpisodeRecorder(tmp_path / "r.rrd", sm, log_every_s=0.01)
    for k in range(5):
        rec.log_tick(
            0.01 * k,
            com=(k, 0.0, 0.9),
            com_ref=(0.0, 0.0, 0.0),
            cop=(0.0, 0.0),
            cop_ref=(0.0, 0.0),
            left_force=0.0,
            right_force=0.0,
            left_sole=(0.0, 0.1, 0.0),
            right_sole=(0.0, -0.1, 0.0),
        )
    rec.log_robot(0.0, data)
    path = rec.close()
    chunks = list(RrdReader(path).store().stream())
    x_meas = [c for c in chunks if c.entity_path == "/plots/com/x_meas" and not c.is_static]
    batch = x_meas[0].to_record_batch().to_pydict()
    values = [v[0] for v in batch["Scalars:scalars"]]
    assert values == [0.0, 1.0, 2.0, 3.0, 4.0]

    g = int(sm.robot_geom_ids[0])
    name = sm.geom_name(g)
    pose = [c for c in chunks if c.entity_path == f"/world/robot/{name}" and not c.is_static]
    batch = pose[0].to_record_batch().to_pydict()
    np.testing.assert_allclose(batch["Transform3D:translation"][0][0], data.geom_xpos[g], atol=1e-6)
    x, y, z, w = batch["Transform3D:quaternion"][0][0]
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.array([w, x, y, z]))
    np.testing.assert_allclose(mat, data.geom_xmat[g], atol=1e-6)


def test_quat_from_mat_matches_mujoco():
    rng = np.random.default_rng(0)
    q_wxyz = rng.normal(size=(500, 4))
    q_wxyz /= np.linalg.norm(q_wxyz, axis=1, keepdims=True)
    q_wxyz *= np.sign(q_wxyz[:, :1])
    mats = np.zeros((500, 9))
    for q, m in zip(q_wxyz, mats, strict=True):
        mujoco.mju_quat2Mat(m, q)
    np.testing.assert_allclose(quat_xyzw_from_mat(mats), q_wxyz[:, [1, 2, 3, 0]], atol=1e-12)


def test_executed_trail_grows_block_by_block(paper_experiment, tmp_path):
    rec = EpisodeRecorder(
        tmp_path / "trail.rrd", paper_experiment, chunk_rows=7, trail_block_rows=10, trail_stride=5
    )
    n = 23
    for k in range(n):
        rec.log_tick(
            0.02 * k,
            com=(0.01 * k, 0.0, 0.9),
            com_ref=(0, 0, 0.9),
            cop=(0, 0),
            cop_ref=(0, 0),
            left_force=0.0,
            right_force=0.0,
            left_sole=(0, 0.1, 0),
            right_sole=(0, -0.1, 0),
        )
    path = rec.close()
    strips: dict[str, list] = {}
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path.startswith("/world/executed/com/"):
            batch = chunk.to_record_batch().to_pydict()
            strips.setdefault(chunk.entity_path, []).extend(
                zip(batch["sim_time"], batch["LineStrips3D:strips"], strict=True)
            )
    assert sorted(strips) == [f"/world/executed/com/{b:04d}" for b in range(3)]
    # block 0: rows at samples 4 and 9; block 1 (prefix + 10 samples): 14, 19; block 2: 22
    lengths = {e: [len(s[0]) for _, s in sorted(rows)] for e, rows in strips.items()}
    assert lengths == {
        "/world/executed/com/0000": [5, 10],
        "/world/executed/com/0001": [6, 11],
        "/world/executed/com/0002": [4],
    }
    last = sorted(strips["/world/executed/com/0002"])[-1][1][0]
    np.testing.assert_allclose([p[0] for p in last], 0.01 * np.arange(19, 23), atol=1e-6)


def test_close_makes_a_complete_file(paper_experiment, tmp_path):
    with EpisodeRecorder(tmp_path / "ctx.rrd", paper_experiment) as rec:
        rec.log_static()
    assert read_entities(rec.path)["world/floor"].static  # leaving the block closes it

    rec = EpisodeRecorder(tmp_path / "c.rrd", paper_experiment, recording_id="complete")
    rec.log_static()
    for k in range(50):
        t = 0.001 * k
        rec.log_tick(
            t,
            com=(0, 0, 0.9),
            com_ref=(0, 0, 0.9),
            cop=(0, 0),
            cop_ref=(0, 0),
            left_force=1.0,
            right_force=1.0,
            left_sole=(0, 0.1, 0),
            right_sole=(0, -0.1, 0),
        )
    path = rec.close()
    assert rec.close() == path  # a second close does nothing
    with pytest.raises(RuntimeError, match="closed"):
        rec.log_step(0, 0.0, "late", {})
    [store] = RrdReader(path).recordings()
    assert store.recording_id == "complete" and store.application_id == "lola"
    assert read_entities(path)["plots/com/z_meas"].rows == 1 + 3  # t = 0, 0.02, 0.04
    # the CLI shipped in the wheel accepts the file
    rerun_cli = Path(sys.executable).with_name("rerun")
    cmd = [str(rerun_cli)] if rerun_cli.exists() else [sys.executable, "-m", "rerun"]
    done = subprocess.run([*cmd, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def _write_tetrahedron(path: Path) -> None:
    vertices = [[0, 0, 0], [0.2, 0, 0], [0, 0.2, 0], [0, 0, 0.2]]
    faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    trimesh.Trimesh(vertices=vertices, faces=faces).export(path)


def test_an_obstacle_of_every_shape_is_logged(tmp_path):
    _write_tetrahedron(tmp_path / "rock.stl")
    data = {
        "start": {"pose": [0.0, 0.0, 0.0]},
        "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
        "obstacles": [
            {
                "name": "a_box",
                "shape": "box",
                "size": [0.1, 0.5, 0.1],
                "pos": [1, 0, 0.05],
                "yaw": 0.4,
            },
            {
                "name": "a_cylinder",
                "shape": "cylinder",
                "radius": 0.05,
                "length": 0.6,
                "axis": [0, 1, 0],
                "pos": [1.5, 0, 0.05],
            },
            {"name": "a_sphere", "shape": "sphere", "radius": 0.1, "pos": [2, 0.5, 0.1]},
            {
                "name": "a_capsule",
                "shape": "capsule",
                "radius": 0.04,
                "length": 0.5,
                "axis": [1, 1, 0],
                "pos": [2.5, -0.5, 0.04],
            },
            {"name": "a_mesh", "shape": "mesh", "file": "rock.stl", "pos": [3, 0.4, 0]},
        ],
    }
    sm = compile_scene(parse_scene(data, source="shapes.toml", folder=tmp_path))
    rec = EpisodeRecorder(tmp_path / "shapes.rrd", sm)
    rec.log_static()
    path = rec.close()
    entities = read_entities(path)
    expected = {
        "a_box": "Boxes3D:half_sizes",
        "a_cylinder": "Cylinders3D:lengths",
        "a_sphere": "Ellipsoids3D:half_sizes",
        "a_capsule": "Capsules3D:lengths",
        "a_mesh": "Mesh3D:vertex_positions",
    }
    for name, component in expected.items():
        entity = entities[f"world/obstacles/{name}"]
        assert entity.static and component in entity.components, (name, entity)
    assert entities["world/floor"].static


def test_sole_rectangle_spans_heel_to_toe():
    rect = sole_rectangle(1.0, 2.0, 0.0, np.pi / 2)
    assert rect.shape == (5, 3)
    np.testing.assert_allclose(rect[0], rect[-1])
    # turned by 90 deg: along the foot is +y, across is -x
    np.testing.assert_allclose(rect[:, 1].min(), 2.0 - 0.08)
    np.testing.assert_allclose(rect[:, 1].max(), 2.0 + 0.18)
    np.testing.assert_allclose(np.ptp(rect[:, 0]), 0.12)


def test_bad_inputs_name_the_problem(paper_experiment, tmp_path):
    rec = EpisodeRecorder(tmp_path / "bad.rrd", paper_experiment)
    with pytest.raises(ValueError, match=r"cop_ref has shape \(3, 4\)"):
        rec.log_plan(
            0.0,
            0,
            [0, 1, 2],
            np.zeros((3, 3)),
            np.zeros((3, 3)),
            np.zeros((3, 3)),
            np.zeros((3, 4)),
        )
    with pytest.raises(ValueError, match="2 flags for 1 footholds"):
        rec.log_footsteps(0.0, [_foothold("left", 0, 0)], step_over=[True, False])
    with pytest.raises(ValueError, match="log_every_s"):
        EpisodeRecorder(tmp_path / "bad2.rrd", paper_experiment, log_every_s=0.0)
    rec.close()


def test_distances_and_predictions_are_recorded(paper_experiment, tmp_path):
    rec = EpisodeRecorder(tmp_path / "dist.rrd", paper_experiment)
    names = (("left_foot", "low_bar"), ("right_shank", "post"))
    p1 = np.array([[0.0, 0.0, 0.05], [0.1, -0.1, 0.3]])
    p2 = p1 + [[0.02, 0.0, 0.0], [0.0, -0.03, 0.0]]
    for k in range(50):
        rec.log_distances(k * 0.0015 * 20, names, p1, p2, np.array([0.02, 0.03]), 0.05)
    times = np.linspace(0.0, 0.8, 90)
    soles = np.zeros((89, 2, 3))
    rec.log_prediction(0.0, 3, times, np.zeros((89, 3)), soles, np.full(89, 0.04), [2.0, 1.5, 1.4])
    rec.close()
    e = read_entities(rec.path)
    for path in (
        "world/distances",
        "plots/distance/left_min",
        "plots/distance/right_min",
        "plots/distance/active_pairs",
        "world/predicted/com",
        "world/predicted/left_foot",
        "plots/predicted/min_distance",
        "plots/cost/step_003",
    ):
        assert path in e and e[path].rows > 0, path
    assert e["plots/cost/step_003"].rows == 3


def test_the_distance_lines_are_cleared_once_when_the_last_pair_leaves(paper_experiment, tmp_path):
    """Samples with active pairs log their lines; the first empty sample after them clears
    world/distances, the following empty ones log nothing there (the plots get every
    sample)."""
    rec = EpisodeRecorder(tmp_path / "clear.rrd", paper_experiment)
    names = (("left_foot", "low_bar"),)
    p1 = np.array([[0.0, 0.0, 0.05]])
    p2 = p1 + 0.02
    active = [True] * 3 + [False] * 5 + [True] * 2 + [False] * 4
    for k, on in enumerate(active):
        t = k * rec.log_every_s
        if on:
            rec.log_distances(t, names, p1, p2, np.array([0.02]), 0.05)
        else:
            rec.log_distances(t, (), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 0.05)
    rec.close()
    e = read_entities(rec.path)
    assert e["world/distances"].rows == 3 + 1 + 2 + 1
    assert e["plots/distance/active_pairs"].rows == len(active)


EPISODE_COURSE = {
    "start": {"pose": [0.0, 0.0, 0.0]},
    "goal": {"pose": [1.2, 0.0, 0.0], "velocity": 0.3},
    "obstacles": [
        {
            "name": "post",
            "shape": "cylinder",
            "radius": 0.06,
            "length": 1.0,
            "pos": [0.6, 0.55, 0.5],
        }
    ],
}


@pytest.mark.episode
def test_an_episode_recording_holds_every_layer(tmp_path):
    """A real (short, deterministic, optimised) episode, read back: shapes, footsteps,
    planned, predicted and executed trajectories, distances, the cost over iterations and
    the planning time against its budget per step, the step's parameters as text."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from sim.episode import EpisodeOptions, run_episode

    scene = parse_scene(EPISODE_COURSE, source="course", folder=tmp_path)
    options = EpisodeOptions(
        out_dir=tmp_path / "run",
        progress=False,
        optimizer=StepOptimizerConfig(deterministic=True, max_integrations=6),
    )
    result = run_episode(scene, options)
    steps = result.summary["steps"]
    assert result.summary["reached_goal"] and steps
    e = read_entities(result.files["recording"])
    layers = [
        "world/obstacles/post",
        "world/robot/left_foot",
        "world/footsteps",
        "world/plan/com",
        "world/predicted/com",
        "world/executed/com/0000",
        "plots/predicted/min_distance",
        "plots/distance/active_pairs",
        "plots/cost/step_000",
        "plots/step/plan_time_s",
        "plots/step/budget_s",
        "plots/step/search_expansions",
        "log/steps",
    ]
    for path in layers:
        assert path in e and e[path].rows > 0, f"{path} missing; recorded: {sorted(e)}"
    # one point per step for the per-step plots (+ the static series style) and one line
    # per step in the text log
    # (the step planned standing, the first, plots its planning time apart: its own limit)
    standing = sum(bool(s["standing"]) for s in steps)
    assert standing >= 1
    assert e["plots/step/plan_time_s"].rows == len(steps) - standing + 1
    assert e["plots/step/standing_plan_time_s"].rows == standing + 1
    assert e["log/steps"].rows == len(steps)
    assert {"sim_time", "step"} <= e["plots/step/budget_s"].timelines
    assert all(s["budget_s"] == s["step_time_s"] and "search_expansions" in s for s in steps)


def test_a_moving_obstacle_moves_in_the_recording(tmp_path):
    """A moving obstacle's entity carries the translation v t where MuJoCo puts its body
    (ObstacleMotion), at the robot's sample times; a static one has no transform."""
    from sim.scene_builder import ObstacleMotion

    sm = compile_scene(load_scene(resolve_scene("moving_obstacle")))
    moving = [o for o in sm.scene.obstacles if o.moving]
    assert moving
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    motion = ObstacleMotion(sm, data)
    rec = EpisodeRecorder(tmp_path / "m.rrd", sm, log_every_s=0.1)
    rec.log_static()
    expected = {}
    for t in (0.0, 0.1, 0.2, 0.3):
        motion.move(data, t)
        mujoco.mj_forward(sm.model, data)
        rec.log_robot(t, data)
        for k, o in enumerate(sm.scene.obstacles):
            if o.moving:
                geom = sm.obstacle_geom_ids[k]
                expected.setdefault(o.name, []).append(data.geom_xpos[geom] - o.pos)
    path = rec.close()
    chunks = list(RrdReader(path).store().stream())
    for o in sm.scene.obstacles:
        rows = [
            c.to_record_batch().to_pydict()
            for c in chunks
            if c.entity_path == f"/world/obstacles/{o.name}" and not c.is_static
        ]
        if not o.moving:
            assert rows == []
            continue
        got = np.array([v[0] for r in rows for v in r["Transform3D:translation"]])
        np.testing.assert_allclose(got, np.array(expected[o.name]), atol=1e-9)
        assert np.abs(got[-1]).max() > 0.01  # it did move


def _packed(rgb) -> int:
    """Rerun's colour as read back: 0xRRGGBBAA (opaque)."""
    r, g, b = rgb
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


def _footstep_rows(path: Path) -> list[tuple]:
    """(strip, colour, radius, label) of every sole drawn in `world/footsteps`, all rows."""
    rows = read_rows(path, "world/footsteps")
    out = []
    for strips, colors, radii, labels in zip(
        rows["LineStrips3D:strips"],
        rows["LineStrips3D:colors"],
        rows["LineStrips3D:radii"],
        rows["LineStrips3D:labels"],
        strict=True,
    ):
        out += list(zip(strips, colors, radii, labels, strict=True))
    return out


def test_footsteps_read_the_step_over_flag_of_the_foothold(paper_experiment, tmp_path):
    """Without `step_over=` the recorder reads `Foothold.step_over`."""
    rec = EpisodeRecorder(tmp_path / "f.rrd", paper_experiment)
    rec.log_footsteps(
        0.0,
        [
            Foothold("left", 0.3, 0.1, 0.0, 0.0),
            Foothold("right", 0.6, -0.1, 0.0, 0.0, SwingParameters(0.1)),
        ],
    )
    drawn = _footstep_rows(rec.close())
    assert [(c, label) for _, c, _, label in drawn] == [
        (_packed(LEFT_RGB), "0 L"),
        (_packed(STEP_OVER_RGB), "1 R over"),
    ]
    assert drawn[1][2] > drawn[0][2]  # wider


@pytest.mark.episode
def test_bar_step_over_highlights_the_step_over_soles(tmp_path):
    """bar_step_over's footsteps over the bar (clearance 0.1 m, above the nominal dz) are
    drawn orange, wider and labelled "over" in every plan the episode logged; the others
    in their foot's colour. (Walking alone: the footholds do not depend on the optimiser.)"""
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene("bar_step_over"))
    over = [fs.clearance_m is not None and fs.clearance_m > NOMINAL_DZ_M for fs in scene.footsteps]
    assert sum(over) == 2 and not all(over)
    result = run_episode(
        scene, EpisodeOptions(out_dir=tmp_path / "run", progress=False, optimizer=None)
    )
    drawn = _footstep_rows(result.files["recording"])
    seen = set()
    for strip, color, radius, label in drawn:
        [k] = [
            k
            for k, fs in enumerate(scene.footsteps)
            if np.allclose(strip, sole_rectangle(fs.pose.x, fs.pose.y, 0.0, fs.pose.yaw), atol=1e-5)
        ]
        seen.add(k)
        foot_rgb = LEFT_RGB if scene.footsteps[k].foot == "left" else RIGHT_RGB
        assert color == _packed(STEP_OVER_RGB if over[k] else foot_rgb), (k, label)
        assert label.endswith(" over") == over[k], (k, label)
        assert radius == pytest.approx(0.008 if over[k] else 0.004), (k, label)
    assert seen == set(range(len(scene.footsteps)))  # every footstep was drawn, both kinds
