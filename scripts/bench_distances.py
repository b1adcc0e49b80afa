"""Benchmark of `robot.collision_model`: Lola stepping over a bar in a course of 10 obstacles.

The left (swing) foot is lifted over a 0.1 m high bar with damped least-squares IK on the left
sole frame (the right sole and the upper body's orientation held), 2 cm above the bar's top;
a post stands 4 cm beside the stance foot, and eight more obstacles lie further along the path.
Printed: the active pairs, then the median time per call of

(a) `CollisionModel.compute(pairs="all")`: placements, cull, exact distances of the candidates
    and the distance Jacobians of the active pairs;
(b) a plain Python loop over all env + self pairs with `coal.distance` per pair (transforms
    built in Python from the geometry placements, no culling, distances and witness points
    read back, no Jacobians);

and their ratio, measured in the same run. Kinematics (`computeJointJacobians` +
`updateFramePlacements`, which the control law runs anyway) is timed apart and is in neither.

Run: `python scripts/bench_distances.py`
"""

from __future__ import annotations

import os
import platform
import time

import coal
import numpy as np
import pinocchio as pin

from robot.collision_model import ALL, ENV, SELF, CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import CONTROL_PERIOD_S, SOLE_HALF_WIDTH_M, home_qpos
from scenes import parse_scene, scenes_dir

N_CALLS = 3000
ACTIVE_DISTANCE_M = 0.05
BAR_HEIGHT_M = 0.1
BAR_X_M = 0.28  # bar centre ahead of the stance foot [m]
CLEARANCE_M = 0.02  # swing sole above the bar's top [m]


def _kinematics(model: pin.Model, data: pin.Data, q: np.ndarray) -> None:
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)


def swing_over_bar(model: pin.Model) -> np.ndarray:
    """`home` with the left sole lifted to 2 cm above the bar (DLS IK, 18 task rows)."""
    data = model.createData()
    q = mj_to_pin_q(home_qpos())
    _kinematics(model, data, q)
    left, right = model.getFrameId("left_sole"), model.getFrameId("right_sole")
    torso = model.getFrameId("torso", pin.BODY)
    targets = {f: data.oMf[f].copy() for f in (left, right, torso)}
    targets[left].translation = np.array(
        [BAR_X_M, data.oMf[left].translation[1], BAR_HEIGHT_M + CLEARANCE_M]
    )
    J = np.zeros((18, model.nv))
    e = np.zeros(18)
    for _ in range(50):
        _kinematics(model, data, q)
        for k, f in enumerate((left, right)):
            Jf = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)
            J[6 * k : 6 * k + 6] = Jf
            e[6 * k : 6 * k + 3] = targets[f].translation - data.oMf[f].translation
            e[6 * k + 3 : 6 * k + 6] = pin.log3(targets[f].rotation @ data.oMf[f].rotation.T)
        J[12:15] = pin.getFrameJacobian(model, data, torso, pin.LOCAL_WORLD_ALIGNED)[3:]
        e[12:15] = pin.log3(targets[torso].rotation @ data.oMf[torso].rotation.T)
        J[15:18] = 0.0  # spare rows
        e[15:18] = 0.0
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(18), e)
        q = pin.integrate(model, q, dq)
        q[7:] = np.clip(q[7:], model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
        if np.linalg.norm(e) < 1e-8:
            break
    return q


def course(model: pin.Model, q: np.ndarray):
    """The bar under the swing foot, a post beside the stance foot, eight obstacles ahead."""
    data = model.createData()
    _kinematics(model, data, q)
    right = data.oMf[model.getFrameId("right_sole")].translation
    obstacles = [
        {"name": "bar", "shape": "box", "size": [0.08, 1.2, BAR_HEIGHT_M],
         "pos": [BAR_X_M, 0.0, BAR_HEIGHT_M / 2]},
        # beside the stance foot (sole half-width 0.06 m): 4 cm gap
        {"name": "post", "shape": "cylinder", "radius": 0.05, "length": 0.5,
         "pos": [right[0], right[1] - SOLE_HALF_WIDTH_M - 0.04 - 0.05, 0.25]},
        {"name": "crate", "shape": "box", "size": [0.3, 0.3, 0.3], "pos": [0.9, 0.45, 0.15],
         "yaw": 0.3},
        {"name": "ball", "shape": "sphere", "radius": 0.12, "pos": [1.2, -0.45, 0.12]},
        {"name": "pipe", "shape": "capsule", "radius": 0.05, "length": 0.8,
         "pos": [1.6, 0.0, 0.05], "axis": [0.0, 1.0, 0.0]},
        {"name": "pillar", "shape": "cylinder", "radius": 0.08, "length": 1.2,
         "pos": [2.0, 0.5, 0.6]},
        {"name": "step", "shape": "box", "size": [0.4, 0.8, 0.05], "pos": [2.4, 0.0, 0.025]},
        {"name": "rock", "shape": "mesh", "file": "meshes/rock.stl", "pos": [2.8, -0.5, 0.0]},
        {"name": "beam", "shape": "capsule", "radius": 0.04, "length": 1.0,
         "pos": [3.2, 0.0, 0.6], "axis": [0.0, 1.0, 0.0]},
        {"name": "bin", "shape": "cylinder", "radius": 0.15, "length": 0.4,
         "pos": [3.6, 0.5, 0.2]},
    ]  # fmt: skip
    return parse_scene(
        {
            "start": {"pose": [-2.0, 0.0, 0.0]},  # the robot is placed by q, not by the start
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": obstacles,
        },
        source="bench_distances",
        folder=scenes_dir(),
    )


class PlainLoop:
    """(b): every env + self pair with coal.distance, transforms built in Python."""

    def __init__(self, cm: CollisionModel, model: pin.Model) -> None:
        self.cm, self.model = cm, model
        self.shapes = [g.geometry for g in cm.geom_model.geometryObjects]
        self.pairs = [(p.first, p.second) for p in cm.geom_model.collisionPairs]
        self.request = coal.DistanceRequest()

    def __call__(self, data: pin.Data) -> list:
        return _plain_loop(self, data)


def _plain_loop(b: PlainLoop, data: pin.Data) -> list:
    gm, gd = b.cm.geom_model, b.cm.geom_data
    pin.updateGeometryPlacements(b.model, data, gm, gd)
    transforms = [coal.Transform3s(M.rotation, M.translation) for M in gd.oMg]
    shapes = b.shapes
    request, result = b.request, coal.DistanceResult()
    out = []
    for g1, g2 in b.pairs:
        result.clear()
        d = coal.distance(shapes[g1], transforms[g1], shapes[g2], transforms[g2], request, result)
        out.append((d, result.getNearestPoint1(), result.getNearestPoint2(), result.normal))
    return out


def _median_us(f, n: int) -> float:
    times = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        f()
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def main() -> None:
    model = load_pin_model()
    q = swing_over_bar(model)
    scene = course(model, q)
    cm = CollisionModel(model, scene)
    data = model.createData()
    _kinematics(model, data, q)

    res = cm.compute(q, data, active_distance_m=ACTIVE_DISTANCE_M, pairs=ALL)
    n_env, n_self = int(cm.pair_mask(ENV).sum()), int(cm.pair_mask(SELF).sum())
    print(f"pairs: {cm.n_pairs} ({n_env} env = 10 leg geoms x {len(cm.obstacle_names)} "
          f"obstacles, {n_self} self); activation distance {ACTIVE_DISTANCE_M} m")  # fmt: skip
    print(f"active: {res.n_active} pairs ({res.n_candidates} passed the bounding-volume cull)")
    for (a, b), d in zip(res.names, res.distance_m, strict=True):
        print(f"  {a:>16s} - {b:<14s} d = {d * 1000:7.2f} mm")
    print(f"min distance: env {res.min_distance_m[ENV] * 1000:.2f} mm, "
          f"self {res.min_distance_m[SELF] * 1000:.2f} mm")  # fmt: skip

    plain_loop = PlainLoop(cm, model)
    plain = plain_loop(data)
    worst = max(abs(plain[p][0] - d) for p, d in zip(res.pair_index, res.distance_m, strict=True))
    print(f"(a) and (b) agree on the active distances to {worst:.1e} m")

    t_kin = _median_us(lambda: _kinematics(model, data, q), N_CALLS)
    swing = cm.pair_mask(ENV, "left") | cm.pair_mask(SELF)
    t_a = _median_us(
        lambda: cm.compute(q, data, active_distance_m=ACTIVE_DISTANCE_M, pairs=ALL), N_CALLS
    )
    t_swing = _median_us(
        lambda: cm.compute(q, data, active_distance_m=ACTIVE_DISTANCE_M, pairs=swing), N_CALLS
    )
    t_b = _median_us(lambda: plain_loop(data), N_CALLS)
    print(f"median over {N_CALLS} calls:")
    print(f"  kinematics (not in (a) or (b))            {t_kin:8.1f} us")
    print(f"  (a) compute, all {cm.n_pairs} pairs                  {t_a:8.1f} us")
    print(f"      compute, swing-leg env + self pairs   {t_swing:8.1f} us")
    print(f"  (b) plain coal.distance loop, {len(plain)} pairs    {t_b:8.1f} us")
    print(f"  ratio (b) / (a)                           {t_b / t_a:8.1f}")
    # the controller tick (eq. 10 with the nullspace criteria) at the same moment, with the
    # swing leg's environment avoidance on and off (self-collision on in both)
    ticks = {}
    for avoid in (False, True):
        law = ControlLaw(
            ControlConfig(avoidance=avoid), model, collision=CollisionModel(model, scene)
        )
        law.kinematics(q)
        ref = TaskReference()
        ref.com_pos_m[:] = law.com_m
        ref.torso_rot[:] = law.data.oMf[law.torso_frame].rotation
        for k, fid in enumerate(law.sole_frames):
            ref.foot_pos_m[k] = law.data.oMf[fid].translation
            ref.foot_rot[k] = law.data.oMf[fid].rotation
        ref.swing, ref.swing_phase, ref.swing_duration_s = 0, 0.5, 0.64
        ticks[avoid] = _median_us(
            lambda law=law, ref=ref: law.step(q.copy(), ref, CONTROL_PERIOD_S), N_CALLS
        )
    print(f"  controller tick, avoidance off            {ticks[False]:8.1f} us")
    print(f"  controller tick, avoidance on             {ticks[True]:8.1f} us")
    print(f"  ratio on / off                            {ticks[True] / ticks[False]:8.2f}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"{platform.platform()}, Python {platform.python_version()}, "
          f"pinocchio {pin.__version__}, coal {coal.__version__}")  # fmt: skip


if __name__ == "__main__":
    main()
