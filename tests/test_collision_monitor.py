"""CollisionMonitor: collisions from signed distances of the collision geometry."""

import mujoco
import numpy as np
import pytest

from robot.model import CONTROL_PERIOD_S, FLOOR_CONTACT_GEOMS
from scenes import load_scene, parse_scene, resolve_scene, scenes_dir
from sim.collision_monitor import CollisionMonitor
from sim.scene_builder import compile_scene, reset

TICK_S = CONTROL_PERIOD_S
GEOM = mujoco.mjtObj.mjOBJ_GEOM


def _scene_with(*obstacles):
    """Flat ground with the robot at the origin and the given obstacles (scene-file dicts)."""
    return parse_scene(
        {
            "start": {"pose": [0.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": list(obstacles),
        },
        source="test_collision_monitor",
        folder=scenes_dir(),
    )


def _box(name="box", size=(0.08, 0.1, 0.1), walkable=False):
    # parked far from the robot; the tests move it with data.mocap_pos
    box = {"name": name, "shape": "box", "size": list(size), "pos": [3.0, 2.0, 0.5]}
    return {**box, "walkable": True} if walkable else box


def _standing(sm):
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    return data


def _move(sm, data, obstacle, pos):
    g = mujoco.mj_name2id(sm.model, GEOM, obstacle)
    data.mocap_pos[sm.model.body_mocapid[sm.model.geom_bodyid[g]]] = pos
    mujoco.mj_forward(sm.model, data)


def _geom(sm, data, name):
    """Centre (3,), rotation (3, 3) and size of a robot geom as it stands in `data`."""
    g = sm.robot_id(GEOM, name)
    return data.geom_xpos[g].copy(), data.geom_xmat[g].reshape(3, 3).copy(), sm.model.geom_size[g]


def _sole_bottom_z(sm, data, name):
    c, r, s = _geom(sm, data, name)
    return c[2] - np.abs(r[2]) @ s


def _pairs(collisions):
    return {frozenset((c.robot_geom, c.other_geom)) for c in collisions}


# ------------------------------------------------------------------ standing


@pytest.mark.parametrize("scene_name", ["flat", "paper_experiment"])
def test_standing_in_home_reports_nothing(scene_name):
    sm = compile_scene(load_scene(resolve_scene(scene_name)))
    data = _standing(sm)
    monitor = CollisionMonitor(sm)
    for k in range(300):
        for _ in range(3):
            mujoco.mj_step(sm.model, data)
        monitor.update(k * TICK_S, data)
    assert monitor.collisions == []
    assert monitor.floor_touch(data) == []
    clearance = monitor.min_clearance_m
    assert set(clearance) == {o.name for o in sm.scene.obstacles}
    # the nearest obstacle of paper_experiment (low_bar) is 1.3 m ahead: far, and positive
    assert all(0.1 <= c < np.inf for c in clearance.values()), clearance


def test_adjacent_bodies_are_not_pairs_though_they_overlap_in_home():
    sm = compile_scene(_scene_with())
    data = _standing(sm)
    monitor = CollisionMonitor(sm)
    pairs = {frozenset(p) for p in monitor.self_collision_pairs}
    adjacent = [
        ("pelvis", "right_thigh"),  # via the two hip links
        ("right_shank", "right_foot"),  # via the ankle link
        ("right_shank", "right_ankle"),
        ("torso", "right_upper_arm"),  # via the shoulder link
        ("shoulders", "left_upper_arm"),
        ("torso", "pelvis"),
        ("torso", "head"),
        ("right_foot", "right_toe"),  # parent and child
        ("right_thigh", "right_shank"),
        ("left_upper_arm", "left_forearm"),
        ("torso", "shoulders"),  # same body
    ]
    for a, b in adjacent:
        assert frozenset((a, b)) not in pairs, (a, b)
    for a, b in [
        ("right_thigh", "left_thigh"),
        ("right_shank", "right_toe"),
        ("torso", "right_forearm"),
        ("pelvis", "left_shank"),
        ("head", "right_foot"),
    ]:
        assert frozenset((a, b)) in pairs, (a, b)
    # pelvis and thigh capsules overlap in home, and are still not reported
    fromto = np.zeros(6)
    dist = mujoco.mj_geomDistance(
        sm.model, data, sm.robot_id(GEOM, "pelvis"), sm.robot_id(GEOM, "right_thigh"), 0.1, fromto
    )
    assert dist < -0.01
    monitor.update(0.0, data)
    assert monitor.collisions == []


# ------------------------------------------------------------------ obstacles


def _box_into_shank(sm, data, depth_m, half_y=0.05):
    """Box centre that puts its +y face `depth_m` inside the right shank capsule.

    In home the shank axis lies in the sagittal plane (constant y), so a face parallel to
    that plane at distance radius - depth from the axis penetrates the capsule by `depth_m`.
    """
    c, r, s = _geom(sm, data, "right_shank")
    assert abs(r[1, 2]) < 1e-9  # the axis has no y component
    face_y = c[1] - (s[0] - depth_m)
    return np.array([c[0], face_y - half_y, c[2]])


def test_planted_penetration_into_the_shank_gives_one_episode_per_contact():
    sm = compile_scene(_scene_with(_box()))
    data = _standing(sm)
    monitor = CollisionMonitor(sm)
    monitor.update(0.0, data)
    assert monitor.collisions == []

    _move(sm, data, "box", _box_into_shank(sm, data, 0.010))
    monitor.update(1 * TICK_S, data)
    (hit,) = monitor.collisions
    assert (hit.robot_geom, hit.other_geom) == ("right_shank", "box")
    assert hit.time_s == pytest.approx(TICK_S)
    assert hit.depth_m == pytest.approx(0.010, abs=1e-3)
    assert hit.end_time_s is None
    # the deepest point lies on the shank's lateral side
    shank_c, _, shank_s = _geom(sm, data, "right_shank")
    assert hit.point_world[1] < shank_c[1] - shank_s[0] + 0.011

    _move(sm, data, "box", _box_into_shank(sm, data, 0.020))
    monitor.update(2 * TICK_S, data)
    _move(sm, data, "box", [3.0, 2.0, 0.5])
    monitor.update(3 * TICK_S, data)
    _move(sm, data, "box", _box_into_shank(sm, data, 0.005))
    monitor.update(4 * TICK_S, data)
    first, second = monitor.collisions
    assert (first.time_s, first.end_time_s) == pytest.approx((TICK_S, 3 * TICK_S))
    assert first.depth_m == pytest.approx(0.020, abs=1e-3)
    assert (second.robot_geom, second.other_geom) == ("right_shank", "box")
    assert second.time_s == pytest.approx(4 * TICK_S)
    assert second.depth_m == pytest.approx(0.005, abs=1e-3)
    assert second.end_time_s is None
    assert monitor.min_clearance_m["box"] == pytest.approx(-0.020, abs=1e-3)

    monitor.reset()
    assert monitor.collisions == [] and monitor.min_clearance_m["box"] == np.inf


def test_clearance_is_exact_near_an_obstacle():
    sm = compile_scene(_scene_with(_box()))
    data = _standing(sm)
    monitor = CollisionMonitor(sm, clearance_range_m=0.1)
    _move(sm, data, "box", _box_into_shank(sm, data, -0.030))  # face 3 cm off the shank
    monitor.update(0.0, data)
    assert monitor.collisions == []
    assert monitor.min_clearance_m["box"] == pytest.approx(0.030, abs=1e-6)


# ------------------------------------------------------------------ self-collision


def test_legs_crossed_by_hip_adduction_collide_with_each_other():
    sm = compile_scene(_scene_with())
    data = _standing(sm)
    for side in ("left", "right"):
        data.qpos[
            sm.model.jnt_qposadr[sm.robot_id(mujoco.mjtObj.mjOBJ_JOINT, f"{side}_hip_adduction")]
        ] = 0.12
    mujoco.mj_forward(sm.model, data)
    monitor = CollisionMonitor(sm)
    monitor.update(0.0, data)
    hits = monitor.collisions
    assert frozenset(("right_foot", "left_foot")) in _pairs(hits), hits
    robot = {sm.geom_name(g) for g in sm.robot_geom_ids}
    fromto = np.zeros(6)
    for hit in hits:
        if hit.other_geom == "floor":
            continue
        assert hit.robot_geom in robot and hit.other_geom in robot
        assert {hit.robot_geom[:4], hit.other_geom[:4]} == {"left", "righ"}  # one from each leg
        dist = mujoco.mj_geomDistance(
            sm.model,
            data,
            sm.robot_id(GEOM, hit.robot_geom),
            sm.robot_id(GEOM, hit.other_geom),
            0.1,
            fromto,
        )
        assert hit.depth_m == pytest.approx(-dist)


def test_cull_misses_no_penetration_at_random_configurations():
    """At random joint angles and obstacle positions the monitor reports exactly the pairs
    that a brute-force check of every pair finds penetrating (soles on obstacles aside)."""
    sm = compile_scene(_scene_with(_box(size=(0.3, 0.3, 0.3))))
    model = sm.model
    data = _standing(sm)
    rng = np.random.default_rng(7)
    box = mujoco.mj_name2id(model, GEOM, "box")
    robot = [int(g) for g in sm.robot_geom_ids]
    soles = {g for g in robot if sm.geom_name(g) in FLOOR_CONTACT_GEOMS}
    probe = CollisionMonitor(sm)
    self_pairs = {frozenset(p) for p in probe.self_collision_pairs}
    fromto = np.zeros(6)
    n_hits = 0
    for _ in range(60):
        reset(sm, data)
        for j in range(1, model.njnt):
            lo, hi = model.jnt_range[j]
            data.qpos[model.jnt_qposadr[j]] = rng.uniform(lo, hi)
        data.qpos[2] -= rng.uniform(0.0, 0.3)
        _move(sm, data, "box", data.qpos[:3] + rng.uniform([-0.5, -0.5, -1.0], [0.5, 0.5, 0.0]))
        monitor = CollisionMonitor(sm)
        monitor.update(0.0, data)
        reported = {frozenset((c.robot_geom, c.other_geom)) for c in monitor.collisions}
        expected, soles_on_box = set(), set()
        for i, a in enumerate(robot):
            others = [(b, "self") for b in robot[i + 1 :]] + [
                (box, "box"),
                (sm.floor_geom_id, "floor"),
            ]
            for b, kind in others:
                key = frozenset((sm.geom_name(a), sm.geom_name(b)))
                if kind == "self" and key not in self_pairs or kind == "floor" and a in soles:
                    continue
                if mujoco.mj_geomDistance(model, data, a, b, 0.01, fromto) < 0.0:
                    (soles_on_box if kind == "box" and a in soles else expected).add(key)
        assert expected <= reported <= expected | soles_on_box
        n_hits += len(expected)
    assert n_hits > 20  # the configurations do collide


# ------------------------------------------------------------------ soles on obstacles


@pytest.mark.parametrize("walkable", [True, False])
def test_sole_standing_on_a_platform_top_is_a_collision_unless_it_is_walkable(walkable):
    sm = compile_scene(_scene_with(_box("platform", size=(0.3, 0.2, 0.02), walkable=walkable)))
    data = _standing(sm)
    foot, _, _ = _geom(sm, data, "right_foot")
    top = _sole_bottom_z(sm, data, "right_foot") + 0.001  # the sole sinks 1 mm into the top
    _move(sm, data, "platform", [foot[0] + 0.03, foot[1], top - 0.01])
    fromto = np.zeros(6)
    dist = mujoco.mj_geomDistance(
        sm.model,
        data,
        sm.robot_id(GEOM, "right_foot"),
        mujoco.mj_name2id(sm.model, GEOM, "platform"),
        0.1,
        fromto,
    )
    assert dist == pytest.approx(-0.001, abs=1e-4)
    monitor = CollisionMonitor(sm)
    monitor.update(0.0, data)
    if not walkable:  # a sole on a bar's or a post's top is a collision
        assert frozenset(("right_foot", "platform")) in _pairs(monitor.collisions)
        return
    assert monitor.collisions == []
    assert monitor.min_clearance_m["platform"] == 0.0  # standing on it counts as touching

    # sunk deeper than the tolerance (5 mm) into the top: a collision
    _move(sm, data, "platform", [foot[0] + 0.03, foot[1], top + 0.009 - 0.01])
    monitor.update(TICK_S, data)
    assert frozenset(("right_foot", "platform")) in _pairs(monitor.collisions)


def test_platform_pushed_into_the_side_of_the_foot_is_a_collision():
    sm = compile_scene(_scene_with(_box("platform", size=(0.3, 0.2, 0.02))))
    data = _standing(sm)
    foot, _, size = _geom(sm, data, "right_foot")
    outer_side_y = foot[1] - size[1]
    # resting on the floor, its +y face 5 mm inside the foot's outer side
    _move(sm, data, "platform", [foot[0], outer_side_y + 0.005 - 0.1, 0.01])
    monitor = CollisionMonitor(sm)
    monitor.update(0.0, data)
    hits = {c.robot_geom: c for c in monitor.collisions}
    assert "right_foot" in hits, monitor.collisions
    assert hits["right_foot"].other_geom == "platform"
    assert hits["right_foot"].depth_m == pytest.approx(0.005, abs=1e-3)


# ------------------------------------------------------------------ floor


def test_geoms_other_than_soles_on_the_floor():
    sm = compile_scene(_scene_with())
    data = _standing(sm)
    monitor = CollisionMonitor(sm)
    assert monitor.floor_touch(data) == []
    ankle_z = _geom(sm, data, "right_ankle")[0][2] - _geom(sm, data, "right_ankle")[2][0]
    assert ankle_z == pytest.approx(0.015, abs=1e-3)  # the ankle capsule clears the floor

    data.qpos[2] -= ankle_z + 0.005  # sink the robot: ankles 5 mm into the floor
    mujoco.mj_forward(sm.model, data)
    assert sorted(monitor.floor_touch(data)) == ["left_ankle", "right_ankle"]
    assert sorted(monitor.floor_touch(data, tolerance_m=-0.01)) == []
    monitor.update(0.0, data)
    assert monitor.floor_touching == monitor.floor_touch(data)  # what the fall check reads
    hits = {c.robot_geom: c for c in monitor.collisions}
    assert set(hits) == {"left_ankle", "right_ankle"}
    assert all(h.other_geom == "floor" for h in hits.values())
    assert hits["right_ankle"].depth_m == pytest.approx(0.005, abs=1e-4)

    data.qpos[2] -= 0.3  # knees down: the shanks reach the floor too
    mujoco.mj_forward(sm.model, data)
    assert {"left_shank", "right_shank"} <= set(monitor.floor_touch(data))
    assert not set(monitor.floor_touch(data)) & FLOOR_CONTACT_GEOMS
    monitor.update(0.01, data)
    assert monitor.floor_touching == monitor.floor_touch(data)


def test_rejects_bad_settings():
    sm = compile_scene(_scene_with())
    with pytest.raises(ValueError, match="margin_m"):
        CollisionMonitor(sm, margin_m=-0.001)
    with pytest.raises(ValueError, match="clearance_range_m"):
        CollisionMonitor(sm, clearance_range_m=0.0)


@pytest.mark.parametrize("scene_name", ["flat", "paper_experiment", "clutter"])
def test_the_tight_cull_drops_only_pairs_beyond_their_reach(scene_name):
    """Of the pairs the bounding spheres keep, the tight boxes' cull
    (sim/monitor_cull_kernel.py) drops only self pairs at least the margin apart and obstacle
    pairs at least the clearance range apart (MuJoCo's own distance), over random postures
    with the limbs moved towards each other, half of them beside an obstacle (boxes, bars,
    cylinders and clutter's mesh); it drops pairs of both kinds."""
    sm = compile_scene(load_scene(resolve_scene(scene_name)))
    model = sm.model
    monitor = CollisionMonitor(sm)
    rng = np.random.default_rng(3)
    fromto = np.zeros(6)
    dropped = {"self": 0, "obstacle": 0}
    for n in range(120):
        data = _random_posture(sm, rng) if n else _standing(sm)
        if n % 2 and sm.scene.obstacles:
            _beside_an_obstacle(sm, data, rng)
        spheres = monitor._candidates(data, tight=False)
        kept = monitor._candidates(data)
        assert set(kept) <= set(spheres)
        for f in set(spheres) - set(kept):
            kind = "self" if f // monitor._nx < monitor._nr else "obstacle"
            reach = monitor._self_margin if kind == "self" else monitor._clearance_range_m
            dist = mujoco.mj_geomDistance(model, data, monitor._g1[f], monitor._g2[f], 1.0, fromto)
            assert dist >= reach - 1e-9, (n, monitor._names[f], dist)
            if kind == "obstacle":  # measured as the monitor does: exactly the range
                g1, g2, cap = monitor._g1[f], monitor._g2[f], monitor._distmax[f]
                capped = mujoco.mj_geomDistance(model, data, g1, g2, cap, fromto)
                assert capped == monitor._clearance_range_m, (n, monitor._names[f], capped)
            dropped[kind] += 1
        if n == 0:
            assert len(kept) < len(spheres) - 5, "at home the tight cull drops few pairs"
    assert dropped["self"] > 500
    assert scene_name == "flat" or dropped["obstacle"] > 20, dropped


@pytest.mark.parametrize("scene_name", ["paper_experiment", "clutter"])
def test_the_tight_cull_changes_no_clearance_and_no_contact(scene_name):
    """Two monitors over the same states, one with the tight-box cull and one without: the
    same clearances per obstacle, contacts and floor contacts after every update, bit for
    bit (states beside obstacles, some touching them)."""
    sm = compile_scene(load_scene(resolve_scene(scene_name)))
    tight, spheres = CollisionMonitor(sm), CollisionMonitor(sm)
    spheres._candidates = lambda data, tight=True: CollisionMonitor._candidates(
        spheres, data, tight=False
    )
    rng = np.random.default_rng(23)
    tick_clearances = 0
    for n in range(80):
        data = _random_posture(sm, rng, 0.6)
        _beside_an_obstacle(sm, data, rng)
        t = n * TICK_S
        tight.update(t, data)
        spheres.update(t, data)
        assert tight._tick_clearance.tobytes() == spheres._tick_clearance.tobytes(), n
        assert tight.min_clearance_m == spheres.min_clearance_m, n
        assert tight.floor_touching == spheres.floor_touching, n
        tick_clearances += int(np.sum(tight._tick_clearance < tight._clearance_range_m))
    assert tight.collisions == spheres.collisions
    assert tick_clearances > 20, "the states never came within the clearance range"


def _beside_an_obstacle(sm, data, rng):
    k = rng.integers(len(sm.scene.obstacles))
    data.qpos[:2] = np.asarray(sm.scene.obstacles[k].pos)[:2] + rng.uniform(-0.4, 0.4, 2)
    mujoco.mj_forward(sm.model, data)


def _random_posture(sm, rng, spread_rad=0.5):
    data = _standing(sm)
    lo, hi = sm.model.jnt_range[1:, 0], sm.model.jnt_range[1:, 1]
    spread = rng.uniform(-spread_rad, spread_rad, sm.model.nq - 7)
    data.qpos[7:] = np.clip(data.qpos[7:] + spread, lo, hi)
    mujoco.mj_forward(sm.model, data)
    return data


def _numpy_spheres(monitor, data):
    """The sphere cull as numpy calls (the formulation the kernel replaced): candidate ids
    (without the tight self cull) and per obstacle the smallest bounding-sphere gap."""
    x = data.geom_xpos[monitor._geoms]
    gram = np.dot(x, x.T)
    sq = gram.diagonal().copy()
    d2 = gram * -2.0
    d2 += sq[:, None]
    d2 += sq[None, :]
    found = (d2 < monitor._cull2).ravel().nonzero()[0].tolist()
    nr = monitor._nr
    height = np.dot(x[:nr], monitor._floor_normal)
    found += [monitor._nx**2 + i for i in (height < monitor._floor_cull).nonzero()[0].tolist()]
    gap = np.sqrt(np.maximum(d2[nr:], 0.0)) - monitor._rsum[nr:]
    return found, np.minimum.reduce(gap[:, :nr], axis=1)


def test_the_compiled_cull_is_the_numpy_formulation_to_the_bit():
    """`cull_pairs` (sim/monitor_cull_kernel.py) passes the same pairs as the numpy sphere
    cull and leaves the same obstacle gaps, bit for bit, over random postures beside
    obstacles of every shape (some within the clearance range, one touching)."""
    sm = compile_scene(load_scene(resolve_scene("paper_experiment")))
    monitor = CollisionMonitor(sm)
    rng = np.random.default_rng(11)
    obstacle_pairs = 0
    for n in range(60):
        data = _random_posture(sm, rng, 0.8)
        if n % 2:  # the robot among the obstacles: put it beside a random one
            _beside_an_obstacle(sm, data, rng)
        found, gap = _numpy_spheres(monitor, data)
        assert monitor._candidates(data, tight=False) == found
        assert monitor._tick_clearance.tobytes() == gap.tobytes()
        obstacle_pairs += sum(monitor._nr <= f // monitor._nx < monitor._nx for f in found)
    assert obstacle_pairs > 20, "the postures never came near an obstacle"
