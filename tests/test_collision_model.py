"""CollisionModel: SSV distances against closed forms and MuJoCo, Jacobians against FD."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from robot.collision_model import (
    ALL,
    ENV,
    SELF,
    CollisionConfig,
    CollisionModel,
)
from robot.kinematics import load_pin_model, mj_to_pin_q, pin_to_mj_q
from robot.model import home_qpos, load_model
from scenes import parse_scene, scenes_dir
from sim.scene_builder import compile_scene

GEOM = mujoco.mjtObj.mjOBJ_GEOM
BIG_M = 10.0  # activation distance that keeps every computed pair [m]

# Obstacles of every shape around the legs of a robot standing at the origin (scene frame).
OBSTACLES = [
    {"name": "bar", "shape": "box", "size": [0.1, 0.8, 0.1], "pos": [0.35, 0.0, 0.05]},
    {
        "name": "block",
        "shape": "box",
        "size": [0.2, 0.2, 0.3],
        "pos": [-0.3, 0.3, 0.15],
        "yaw": 0.5,
    },
    {"name": "post", "shape": "cylinder", "radius": 0.06, "length": 0.6, "pos": [0.0, -0.4, 0.3]},
    {
        "name": "log",
        "shape": "cylinder",
        "radius": 0.05,
        "length": 0.5,
        "pos": [0.1, 0.45, 0.2],
        "axis": [1.0, 0.0, 0.2],
        "yaw": 0.4,
    },
    {"name": "ball", "shape": "sphere", "radius": 0.08, "pos": [0.25, -0.25, 0.3]},
    {
        "name": "pipe",
        "shape": "capsule",
        "radius": 0.04,
        "length": 0.5,
        "pos": [-0.25, -0.2, 0.4],
        "axis": [0.0, 1.0, 0.3],
        "yaw": -0.3,
    },
    {"name": "rock", "shape": "mesh", "file": "meshes/rock.stl", "pos": [0.3, 0.35, 0.0]},
]


def _scene(obstacles=OBSTACLES):
    return parse_scene(
        {
            "start": {"pose": [-4.0, 0.0, 0.0]},
            "goal": {"pose": [4.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": obstacles,
        },
        source="test_collision_model",
        folder=scenes_dir(),
    )


@pytest.fixture(scope="module")
def pin_model():
    return load_pin_model()


@pytest.fixture(scope="module")
def scene():
    return _scene()


@pytest.fixture(scope="module")
def cm(pin_model, scene):
    return CollisionModel(pin_model, scene)


def _random_q(model, rng, spread=0.5, base_xy=0.15):
    """home with the joints moved by up to `spread` of their range and the base shifted."""
    q = mj_to_pin_q(home_qpos())
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    q[7:] = np.clip(q[7:] + spread * 0.5 * (hi - lo) * rng.uniform(-1, 1, lo.size), lo, hi)
    q[0:2] = rng.uniform(-base_xy, base_xy, 2)
    q[2] += rng.uniform(-0.05, 0.05)
    yaw = rng.uniform(-np.pi, np.pi)
    tilt = rng.uniform(-0.1, 0.1, 2)
    R = pin.rpy.rpyToMatrix(tilt[0], tilt[1], yaw)
    q[3:7] = pin.Quaternion(R).coeffs()  # (x, y, z, w)
    return q


def _kinematics(model, data, q):
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)


def _all_distances(cm, model, data, q, pairs=ALL):
    """Exact signed distance of every requested pair (n_pairs,), NaN where not requested."""
    _kinematics(model, data, q)
    res = cm.compute(q, data, active_distance_m=BIG_M, pairs=pairs, cull=False)
    out = np.full(cm.n_pairs, np.nan)
    out[res.pair_index] = res.distance_m
    return out


# ------------------------------------------------------------------ closed forms


def _point_segment(p, a, b):
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _segment_segment(p1, q1, p2, q2):
    """Closest distance of two segments (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    c, b = d1 @ r, d1 @ d2
    denom = a * e - b * b
    s = np.clip((b * f - c * e) / denom, 0.0, 1.0) if denom > 1e-14 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, np.clip(-c / a, 0.0, 1.0)
    elif t > 1.0:
        t, s = 1.0, np.clip((b - c) / a, 0.0, 1.0)
    return float(np.linalg.norm((p1 + s * d1) - (p2 + t * d2)))


def _sphere_box(centre, radius, T_box, half):
    x = T_box.rotation.T @ (centre - T_box.translation)
    outside = np.maximum(np.abs(x) - half, 0.0)
    if np.any(outside > 0.0):
        return float(np.linalg.norm(outside)) - radius
    return -float(np.min(half - np.abs(x))) - radius


def _segment(T, half_length):
    axis = T.rotation[:, 2] * half_length
    return T.translation - axis, T.translation + axis


def test_distances_match_closed_forms(pin_model, scene):
    """Point-segment (sphere-capsule), segment-segment (capsule-capsule), sphere-box."""
    rng = np.random.default_rng(0)
    cm = CollisionModel(pin_model, scene)
    data = pin_model.createData()
    gm, gd = cm.geom_model, cm.geom_data
    gid = {g.name: i for i, g in enumerate(gm.geometryObjects)}
    ball, pipe = scene.obstacles[4], scene.obstacles[5]
    checked = {"point_segment": 0, "segment_segment": 0, "sphere_box": 0, "penetrating": 0}
    for _ in range(40):
        q = _random_q(pin_model, rng)
        # obstacles at random poses near the legs
        cm.set_obstacle_pose("ball", [*rng.uniform(-0.3, 0.3, 2), rng.uniform(0.0, 0.8)], 0.0)
        cm.set_obstacle_pose(
            "pipe", [*rng.uniform(-0.3, 0.3, 2), rng.uniform(0.0, 0.8)], rng.uniform(-3, 3)
        )
        dist = _all_distances(cm, pin_model, data, q)
        pin.updateGeometryPlacements(pin_model, data, gm, gd)
        T = {name: gd.oMg[i] for name, i in gid.items()}
        c_ball = T["ball"].translation
        pipe_ends = _segment(T["pipe"], 0.5 * pipe.length)
        for p, (a, b) in enumerate(cm.pair_names):
            if b == "ball" and a.endswith(("shank", "thigh", "ankle")):
                shape = gm.geometryObjects[gid[a]].geometry
                expected = (
                    _point_segment(c_ball, *_segment(T[a], shape.halfLength))
                    - shape.radius
                    - ball.radius
                )
                kind = "point_segment"
            elif b == "pipe" and a.endswith(("shank", "thigh", "ankle")):
                shape = gm.geometryObjects[gid[a]].geometry
                expected = (
                    _segment_segment(*_segment(T[a], shape.halfLength), *pipe_ends)
                    - shape.radius
                    - pipe.radius
                )
                kind = "segment_segment"
            elif b == "ball" and a.endswith(("foot", "toe")):
                half = gm.geometryObjects[gid[a]].geometry.halfSide
                expected = _sphere_box(c_ball, ball.radius, T[a], half)
                kind = "sphere_box"
            else:
                continue
            assert dist[p] == pytest.approx(expected, abs=1e-6), (a, b)
            checked[kind] += 1
            checked["penetrating"] += expected < 0.0
        # robot-robot capsules: segment-segment too
        for (a, b), d in zip(cm.pair_names, dist, strict=True):
            ga, gb = gm.geometryObjects[gid[a]].geometry, gm.geometryObjects[gid[b]].geometry
            if isinstance(ga, type(gb)) and hasattr(ga, "halfLength"):
                expected = (
                    _segment_segment(*_segment(T[a], ga.halfLength), *_segment(T[b], gb.halfLength))
                    - ga.radius
                    - gb.radius
                )
                assert d == pytest.approx(expected, abs=1e-6), (a, b)
                checked["segment_segment"] += 1
    assert min(checked.values()) >= 5, checked


def test_witness_points_and_normal_conventions(cm, pin_model):
    """|p2 - p1| = |d|, n unit, p2 - p1 = d n (also when penetrating)."""
    rng = np.random.default_rng(1)
    data = pin_model.createData()
    n_penetrating = 0
    for _ in range(30):
        q = _random_q(pin_model, rng)
        _kinematics(pin_model, data, q)
        res = cm.compute(q, data, active_distance_m=0.1, pairs=ALL)
        np.testing.assert_allclose(np.linalg.norm(res.normal, axis=1), 1.0, atol=1e-9)
        np.testing.assert_allclose(res.p2 - res.p1, res.distance_m[:, None] * res.normal, atol=1e-6)
        n_penetrating += int(np.sum(res.distance_m < -1e-3))
        for (a, _), p in zip(res.names, res.pair_index, strict=True):
            assert cm.pair_names[p][0] == a
            assert a in cm.robot_geometry_names
    assert n_penetrating > 5


# ------------------------------------------------------------------ against MuJoCo


def test_distances_match_mujoco(cm, pin_model, scene):
    """Robot-obstacle distances equal `mj_geomDistance`'s for pairs closer than 0.1 m."""
    sm = compile_scene(scene)
    mj_data = mujoco.MjData(sm.model)
    rng = np.random.default_rng(2)
    data = pin_model.createData()
    robot = {sm.geom_name(g): int(g) for g in sm.robot_geom_ids}
    obstacles = {sm.geom_name(g): int(g) for g in sm.obstacle_geom_ids}
    env = np.flatnonzero(cm.pair_mask(ENV))
    compared, shapes = 0, set()
    fromto = np.zeros(6)
    for _ in range(40):
        q = _random_q(pin_model, rng, spread=0.4, base_xy=0.2)
        mj_data.qpos[:] = pin_to_mj_q(q)
        mujoco.mj_kinematics(sm.model, mj_data)
        dist = _all_distances(cm, pin_model, data, q, pairs=ENV)
        for p in env:
            a, b = cm.pair_names[p]
            d_mj = mujoco.mj_geomDistance(sm.model, mj_data, robot[a], obstacles[b], 0.1, fromto)
            if d_mj >= 0.1:
                assert dist[p] >= 0.1 - 1e-4, (a, b)
                continue
            if d_mj > 0.0:
                assert dist[p] == pytest.approx(d_mj, abs=1e-4), (a, b)
                compared += 1
                shapes.add(scene.obstacles[[o.name for o in scene.obstacles].index(b)].shape)
            else:  # penetrating: MuJoCo's depth is exact for some pairs only; the sign agrees
                assert dist[p] < 1e-4, (a, b, d_mj, dist[p])
    assert compared >= 30
    assert shapes == {"box", "cylinder", "sphere", "capsule", "mesh"}


def test_geometry_follows_the_mjcf(cm):
    model = load_model()
    names = {
        mujoco.mj_id2name(model, GEOM, g)
        for g in range(model.ngeom)
        if model.geom_contype[g] | model.geom_conaffinity[g]
    }
    assert set(cm.robot_geometry_names) == names
    assert cm.obstacle_names == tuple(o["name"] for o in OBSTACLES)


# ------------------------------------------------------------------ pair lists


def test_pair_lists(cm):
    env = [cm.pair_names[p] for p in np.flatnonzero(cm.pair_mask(ENV))]
    legs = [
        f"{s}_{p}" for s in ("left", "right") for p in ("foot", "toe", "ankle", "shank", "thigh")
    ]
    assert set(env) == {(a, b) for a in legs for b in cm.obstacle_names}
    left = [cm.pair_names[p] for p in np.flatnonzero(cm.pair_mask(ENV, "left"))]
    assert left and all(a.startswith("left_") for a, _ in left)
    selfp = {cm.pair_names[p] for p in np.flatnonzero(cm.pair_mask(SELF))}
    assert ("left_foot", "right_foot") in selfp
    assert ("left_thigh", "right_shank") in selfp
    assert ("right_forearm", "torso") in selfp
    assert ("left_forearm", "left_thigh") in selfp
    # upper arms hang from the torso through a joint group without geoms: adjacent
    assert ("left_upper_arm", "torso") not in selfp
    assert ("left_upper_arm", "shoulders") not in selfp
    assert len(selfp) == 25 + 4 * 5 - 2 * 2


def test_robot_alone_has_self_pairs_only(pin_model):
    cm = CollisionModel(pin_model)
    assert not cm.pair_mask(ENV).any()
    data = pin_model.createData()
    q = mj_to_pin_q(home_qpos())
    _kinematics(pin_model, data, q)
    res = cm.compute(q, data, pairs=ENV)
    assert res.n_active == 0 and res.min_distance_m[ENV] == np.inf


# ------------------------------------------------------------------ Jacobians


def _fd_jacobian(cm, model, q, pairs, h=1e-5):
    # h: GJK converges to ~1e-9 m on curved shapes (1e-4 relative noise at this step); a
    # larger step meets the curvature of deeply penetrating capsules (1/|s1 - s2|)
    data = model.createData()
    J = np.zeros((len(pairs), model.nv))
    for i in range(model.nv):
        dv = np.zeros(model.nv)
        dv[i] = h
        plus = _all_distances(cm, model, data, pin.integrate(model, q, dv))[pairs]
        minus = _all_distances(cm, model, data, pin.integrate(model, q, -dv))[pairs]
        J[:, i] = (plus - minus) / (2.0 * h)
    return J


@pytest.mark.parametrize("group", [ENV, SELF])
def test_distance_jacobian_matches_finite_differences(pin_model, scene, group):
    """dd/dq at random configurations, separated and penetrating pairs, with the free-flyer.

    Tolerance per entry: 1e-4 relative to the row's largest entry, or 1e-6 absolute. GJK is
    run to 1e-12 here so that its convergence on curved shapes is not what the FD measures.
    """
    cm = CollisionModel(pin_model, scene, CollisionConfig(gjk_tolerance=1e-12))
    rng = np.random.default_rng(3 if group == ENV else 4)
    data = pin_model.createData()
    n_checked = n_penetrating = 0
    for _ in range(12):
        q = _random_q(pin_model, rng, spread=0.7 if group == SELF else 0.5)
        _kinematics(pin_model, data, q)
        res = cm.compute(q, data, active_distance_m=0.1, pairs=group)
        if res.n_active == 0:
            continue
        pairs, J = res.pair_index.copy(), res.J_d.copy()
        J_fd = _fd_jacobian(cm, pin_model, q, pairs)
        for row, p in enumerate(pairs):
            scale = max(np.max(np.abs(J_fd[row])), 1.0)
            err = np.abs(J[row] - J_fd[row])
            assert np.all(err <= np.maximum(1e-4 * scale, 1e-6)), (cm.pair_names[p], err.max())
            n_checked += 1
            n_penetrating += res.distance_m[row] < 0.0
    assert n_checked >= 15
    assert n_penetrating >= 3


def test_jacobian_equals_local_world_aligned_formula(cm, pin_model):
    """J_d = n^T (J_p2 - J_p1), J_p = J_lin - skew(p - o_j) J_ang (LOCAL_WORLD_ALIGNED)."""
    rng = np.random.default_rng(5)
    data = pin_model.createData()
    gm = cm.geom_model
    gid = {g.name: i for i, g in enumerate(gm.geometryObjects)}
    for _ in range(5):
        q = _random_q(pin_model, rng)
        _kinematics(pin_model, data, q)
        res = cm.compute(q, data, active_distance_m=0.1, pairs=ALL)
        assert res.n_active > 0
        for row, (a, b) in enumerate(res.names):
            J = np.zeros(pin_model.nv)
            for name, p, sign in ((a, res.p1[row], -1.0), (b, res.p2[row], 1.0)):
                j = gm.geometryObjects[gid[name]].parentJoint
                if j == 0:
                    continue
                Jj = pin.getJointJacobian(pin_model, data, j, pin.LOCAL_WORLD_ALIGNED)
                r = p - data.oMi[j].translation
                J += sign * res.normal[row] @ (Jj[:3] - pin.skew(r) @ Jj[3:])
            np.testing.assert_allclose(res.J_d[row], J, atol=1e-10)


# ------------------------------------------------------------------ culling


def test_culling_keeps_every_active_pair(cm, pin_model):
    rng = np.random.default_rng(6)
    data = pin_model.createData()
    n_active = 0
    for _ in range(60):
        q = _random_q(pin_model, rng, spread=0.6, base_xy=0.3)
        _kinematics(pin_model, data, q)
        for d_a in (0.02, 0.05, 0.15):
            culled = cm.compute(q, data, active_distance_m=d_a, pairs=ALL)
            pairs, dist = culled.pair_index.copy(), culled.distance_m.copy()
            assert culled.n_candidates < cm.n_pairs
            full = cm.compute(q, data, active_distance_m=d_a, pairs=ALL, cull=False)
            np.testing.assert_array_equal(pairs, full.pair_index)
            np.testing.assert_allclose(dist, full.distance_m, atol=1e-8)  # GJK: 1e-9
            n_active += pairs.size
    assert n_active > 100


def test_mask_and_min_distance(cm, pin_model):
    rng = np.random.default_rng(7)
    data = pin_model.createData()
    mask = cm.pair_mask(ENV, "left")
    for _ in range(10):
        q = _random_q(pin_model, rng)
        dist = _all_distances(cm, pin_model, data, q)
        res = cm.compute(q, data, active_distance_m=0.05, pairs=mask)
        expected = np.flatnonzero(mask & (dist < 0.05))
        np.testing.assert_array_equal(res.pair_index, expected)
        d_cull = 0.05 + cm.config.cull_margin_m
        assert res.min_distance_m[ENV] == pytest.approx(min(dist[mask].min(), d_cull))
        assert res.min_distance_m[SELF] == np.inf


def test_a_resolved_selection_asks_the_same_pairs_as_its_mask(cm, pin_model):
    """compute(pairs=cm.selection(mask)) gives what compute(pairs=mask) gives, and a
    selection passes through selection() unchanged."""
    rng = np.random.default_rng(9)
    data = pin_model.createData()
    mask = cm.pair_mask(ENV, "right") | cm.pair_mask(SELF)
    selection = cm.selection(mask)
    assert cm.selection(selection) is selection
    for _ in range(10):
        q = _random_q(pin_model, rng, spread=0.6, base_xy=0.3)
        _kinematics(pin_model, data, q)
        by_mask = cm.compute(q, data, active_distance_m=0.05, pairs=mask)
        pairs, dist, J_d = by_mask.pair_index.copy(), by_mask.distance_m.copy(), by_mask.J_d.copy()
        by_selection = cm.compute(q, data, active_distance_m=0.05, pairs=selection)
        assert np.array_equal(by_selection.pair_index, pairs)
        assert np.array_equal(by_selection.distance_m, dist)
        assert np.array_equal(by_selection.J_d, J_d)
        assert by_selection.min_distance_m == by_mask.min_distance_m


def test_set_obstacle_pose_moves_the_obstacle(pin_model):
    scene = _scene([{"name": "ball", "shape": "sphere", "radius": 0.05, "pos": [2.0, 2.0, 0.3]}])
    cm = CollisionModel(pin_model, scene)
    data = pin_model.createData()
    q = mj_to_pin_q(home_qpos())
    _kinematics(pin_model, data, q)
    assert cm.compute(q, data).n_active == 0
    shank = data.oMf[pin_model.getFrameId("left_shank", pin.BODY)].translation
    cm.set_obstacle_pose("ball", shank + [0.0, 0.09, -0.2], 0.3)
    res = cm.compute(q, data)
    assert ("left_shank", "ball") in res.names
    with pytest.raises(KeyError, match="ball"):
        cm.set_obstacle_pose("nope", [0, 0, 0], 0.0)


def test_rounded_soles_keep_their_outer_extent(pin_model):
    """A sole with a swept-sphere radius keeps its face distances (corners get rounder)."""
    scene = _scene([{"name": "ball", "shape": "sphere", "radius": 0.05, "pos": [2.0, 2.0, 0.3]}])
    sharp = CollisionModel(pin_model, scene)
    round_ = CollisionModel(pin_model, scene, CollisionConfig(sole_rounding_m=0.005))
    data = pin_model.createData()
    q = mj_to_pin_q(home_qpos())
    _kinematics(pin_model, data, q)
    sole = data.oMf[pin_model.getFrameId("left_sole")].translation
    for cm in (sharp, round_):
        cm.set_obstacle_pose("ball", sole + [0.015, 0.0, -0.08], 0.0)  # below the sole's face
    d = [cm.compute(q, data, pairs=cm.pair_mask(ENV, "left")) for cm in (sharp, round_)]
    i = [r.names.index(("left_foot", "ball")) for r in d]
    assert d[0].distance_m[i[0]] == pytest.approx(d[1].distance_m[i[1]], abs=1e-9)
    assert d[0].distance_m[i[0]] == pytest.approx(0.08 - 0.05, abs=1e-9)


def test_config_validation():
    with pytest.raises(ValueError, match="active_distance_m"):
        CollisionConfig(active_distance_m=0.0)
    with pytest.raises(ValueError, match="cull_margin_m"):
        CollisionConfig(cull_margin_m=-1.0)


def test_the_tight_cull_bound_never_exceeds_coals_distance():
    """broadphase_kernel.box_gap less both radii is a lower bound of the distance of two
    swept boxes (capsules, rounded boxes, spheres), nearly parallel ones included (a bound
    above the distance would drop a pair that is close): against coal on 4000 random pairs,
    within coal's 1e-9 m tolerance."""
    import coal

    from robot.broadphase_kernel import box_gap

    rng = np.random.default_rng(21)
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-12
    worst = -np.inf

    def shape(kind):
        if kind == "capsule":
            r, h = rng.uniform(0.02, 0.06), rng.uniform(0.05, 0.25)
            return coal.Capsule(r, 2 * h), np.array([0.0, 0.0, h]), r
        if kind == "sphere":
            r = rng.uniform(0.02, 0.1)
            return coal.Sphere(r), np.zeros(3), r
        half = rng.uniform(0.02, 0.15, 3)
        return coal.Box(*(2 * half)), half, 0.0

    for n in range(4000):
        kinds = rng.choice(["capsule", "sphere", "box"], 2)
        (sa, ha, ra), (sb, hb, rb) = shape(kinds[0]), shape(kinds[1])
        Ra = pin.exp3(rng.uniform(-3, 3, 3))
        tilt = 10.0 ** rng.uniform(-8, -1) if n % 2 else rng.uniform(-3, 3)
        Rb = Ra @ pin.exp3(tilt * rng.standard_normal(3) / np.sqrt(3))  # often near parallel
        ca = rng.uniform(-0.1, 0.1, 3)
        cb = ca + rng.standard_normal(3) * rng.uniform(0.05, 0.4)
        res = coal.DistanceResult()
        d = coal.distance(sa, coal.Transform3s(Ra, ca), sb, coal.Transform3s(Rb, cb), req, res)
        if d <= 0.0:
            continue
        bound = box_gap(ca, Ra, ha, cb, Rb, hb) - ra - rb
        worst = max(worst, bound - d)
    assert worst <= 1e-9, worst
    # side by side, tilted by about 1e-6 rad: an edge axis's length 1 - cos^2 cancels
    # (a bound of 0.0600034 m for 0.0599970 m, before it was measured from the axis itself)
    cap, h = coal.Capsule(0.03, 0.4), np.array([0.0, 0.0, 0.2])
    for theta in np.linspace(0.9e-6, 1.2e-6, 31):
        Rb, cb = pin.exp3(np.array([theta, 0.0, 0.0])), np.array([0.12 - 3e-6, 0.0, 0.0])
        res = coal.DistanceResult()
        d = coal.distance(cap, coal.Transform3s(np.eye(3), np.zeros(3)), cap,
                          coal.Transform3s(Rb, cb), req, res)  # fmt: skip
        bound = box_gap(np.zeros(3), np.eye(3), h, cb, Rb, h) - 0.06
        assert bound <= d + 1e-9, (theta, bound, d)
