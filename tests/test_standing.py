"""Holding `home` with the actuators, Lola stands 10 s on flat ground."""

import mujoco
import numpy as np

from scenes import load_scene, resolve_scene
from sim.scene_builder import compile_scene, reset


def test_stands_ten_seconds_without_drift_or_warnings():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    torso = sm.robot_id(mujoco.mjtObj.mjOBJ_BODY, "torso")
    com0 = data.subtree_com[torso].copy()
    z0 = data.xpos[torso][2]
    n = int(round(10.0 / sm.model.opt.timestep))
    min_z = np.inf
    for _ in range(n):
        mujoco.mj_step(sm.model, data)
        min_z = min(min_z, data.xpos[torso][2])
    drift = np.linalg.norm(data.subtree_com[torso] - com0)
    assert drift < 0.01, f"CoM drifted {drift * 1e3:.1f} mm"
    assert min_z > 0.9 * z0  # did not fall or sag
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    # only soles and toes touch the floor
    for i in range(data.ncon):
        names = {sm.geom_name(data.contact[i].geom1), sm.geom_name(data.contact[i].geom2)}
        assert names <= {"floor", "left_foot", "right_foot", "left_toe", "right_toe"}, names
