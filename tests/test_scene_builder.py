"""Every shipped scene composes, compiles and steps without MuJoCo warnings."""

import mujoco
import numpy as np
import pytest

from robot.model import JOINT_NAMES
from scenes import list_scenes, load_scene
from sim.scene_builder import compile_scene, reset, start_qpos

SHIPPED = list_scenes()


def test_ships_the_required_scenes():
    names = {p.stem for p in SHIPPED}
    assert {"flat", "paper_simulation", "paper_experiment"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_scene_compiles_and_steps(path):
    scene = load_scene(path)
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    # the robot keeps lola.xml's qpos layout: root free joint, then the 24 joints in order
    assert sm.model.nq == 31 and sm.model.nu == 24
    assert [sm.geom_name(g) for g in sm.obstacle_geom_ids] == [o.name for o in scene.obstacles]
    for j, name in enumerate(JOINT_NAMES, start=1):
        assert sm.model.joint(j).name == "lola/" + name
    for _ in range(200):
        mujoco.mj_step(sm.model, data)
    assert all(w.number == 0 for w in data.warning)
    # standing at the start pose: the point midway between the soles is the start pose
    mid = 0.5 * (data.site("lola/left_sole").xpos + data.site("lola/right_sole").xpos)
    np.testing.assert_allclose(mid[:2], [scene.start.x, scene.start.y], atol=5e-3)


def test_start_pose_rotates_the_robot():
    scene = load_scene(SHIPPED[0])
    from dataclasses import replace

    from scenes import Pose2D

    turned = replace(scene, start=Pose2D(1.0, -2.0, np.pi / 2))
    sm = compile_scene(turned)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    left = data.site("lola/left_sole").xpos
    right = data.site("lola/right_sole").xpos
    mid = 0.5 * (left + right)
    np.testing.assert_allclose(mid[:2], [1.0, -2.0], atol=1e-6)
    # facing +y: the left foot lies at -x of the right one
    assert left[0] < right[0] - 0.15
    np.testing.assert_allclose(sm.qpos_start, start_qpos(turned))


def test_geom_names_have_no_prefix():
    sm = compile_scene(load_scene(SHIPPED[0]))
    names = {sm.geom_name(g) for g in sm.robot_geom_ids}
    assert {"right_shank", "left_thigh", "torso", "head", "left_foot"} <= names
    assert not any(n.startswith("lola/") for n in names)
