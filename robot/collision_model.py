"""Swept-sphere-volume (SSV) collision model of Lola and the scene, with distance Jacobians.

The paper's controller pushes the swing leg away from obstacles along distance gradients
(eqs. 11-12), keeps links apart in the nullspace (H_y) and the prediction checks each step for
collisions; all of them ask this module for signed distances d and dd/dq.

Geometry (a pinocchio `GeometryModel` of coal shapes, built in `robot/collision_geometry.py`;
the broadphase's per-selection data in `robot/pair_selection.py`):
- Robot: the collision geoms of `sim/assets/lola.xml` as MuJoCo compiles them (same bodies,
  sizes and poses as the simulation's contacts), named as in the MJCF: capsules as
  `coal.Capsule(radius, 2 * half_length)` (MuJoCo's capsule frame has its axis along z, as
  coal's), the head as a `coal.Sphere` (in no pair so far), the soles (`left_foot`,
  `left_toe`, ...) as `coal.Box`.
  Soles: `CollisionConfig.sole_rounding_m` (default 0) turns a sole into a rounded box of the
  same outer extents (core box shrunk by r, swept-sphere radius r). The default keeps the sharp
  box, so that distances equal MuJoCo's and the collision monitor's exactly; the gradient of a
  box distance jumps where the closest feature changes (face to edge), which the controller's
  small steps tolerate.
- Environment (world-fixed, parent joint 0): box -> `coal.Box` (yawed), cylinder ->
  `coal.Cylinder`, sphere -> `coal.Sphere`, capsule -> `coal.Capsule`, oriented by the axis and
  then the yaw as `sim/scene_builder.py` does; a mesh -> `coal.Convex` of the convex hull of its
  vertices (trimesh), which never under-approximates the mesh (MuJoCo collides meshes by their
  convex hull too). Obstacles can be moved with :meth:`CollisionModel.set_obstacle_pose`.

Pairs (indices into `geom_model.collisionPairs`, env pairs first):
- "env": every leg geom of both legs (foot, toe, ankle, shank, thigh) against every obstacle;
  the controller selects the swing leg's with :meth:`CollisionModel.pair_mask`.
- "self": each left leg geom against each right leg geom (swing against stance leg), and the
  arms (upper arm, forearm) against the trunk (torso, shoulders, pelvis) and both thighs,
  without pairs of adjacent bodies (`sim.collision_monitor.adjacent_bodies`: the upper arms
  against the torso's geoms).

Signs and frames (world): the robot geom is object 1 (for self pairs, the first named geom),
`p1`/`p2` are the witness points on objects 1/2 and `normal` is coal's unit normal from object
1 to object 2. For separated shapes normal = (p2 - p1) / |p2 - p1|; for penetrating ones
(d < 0) p2 - p1 = d * normal still holds, i.e. the normal keeps pointing in the direction in
which object 2 must move (relative to object 1) to separate, so d grows along +normal in both
cases and

    dd/dq = normal^T (J_p2 - J_p1)                                     # (k, nv)

with J_p the translational Jacobian of a witness point held fixed on its link (pinocchio's v;
obstacles have J = 0): J_p = J_lin - skew(p - o_j) J_ang for `pin.getJointJacobian(...,
LOCAL_WORLD_ALIGNED)` of the link's joint j. It is evaluated from the WORLD joint Jacobians
`data.J` that `computeJointJacobians` leaves: n^T J_p = [n; p x n]^T data.J S(j), S(j) the 0/1
mask of the columns that move joint j; since p2 - p1 is parallel to n, p2 x n = p1 x n and

    J_d = [n; p1 x n]^T data.J * (S(j2) - S(j1))                      # one product for all k

(shared ancestors, e.g. the floating base for self pairs, cancel exactly).

Cost: reading results back from the bindings is what costs (see `/work/shared/notes/stack.md`);
so geometry centres are read only for the robot geoms of the requested pairs, and far pairs are
culled in numpy before any narrowphase call: the robot geom's bounding sphere against the other
geometry's bound (obstacles: a box in their own frame swept by a radius, exact for boxes; robot
geoms: bounding spheres). Narrowphase calls (`pin.computeDistance` on the pair: measured
~1.5-3 us, against ~10 us for `coal.distance` with transforms built in Python) and reads happen
only for the candidates. `scripts/bench_distances.py` times it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
import pinocchio as pin

from robot.adjacency import adjacent_bodies
from robot.broadphase_kernel import close_pairs
from robot.collision_geometry import (
    FEET_PROXY_SUFFIX,
    CullBounds,
    add_obstacles,
    add_robot_geometries,
    obstacle_rotation,
)
from robot.exceptions import RobotError
from robot.kinematics import joint_supports
from robot.model import SIDES, load_model
from robot.pair_selection import PairSelection, PairTable
from robot.placement_views import placement_view
from scenes import Scene

ENV = "env"
SELF = "self"
ALL = "all"
GROUPS = (ENV, SELF)
#: Leg geoms (per side, `{side}_{part}`) that meet obstacles and the other leg.
LEG_PARTS = ("foot", "toe", "ankle", "shank", "thigh")
#: The leg geoms that come down onto walkable tops (the ankle's capsule is 1.5 cm above a
#: resting sole): they meet a walkable box's feet proxy.
FEET_PARTS = ("foot", "toe", "ankle")
#: Arm geoms (per side) checked against the trunk and the thighs.
ARM_PARTS = ("upper_arm", "forearm")
#: Upper-body geoms checked against the obstacles ("body" pairs: kept clear in the
#: nullspace, since the swing-foot avoidance cannot move them).
BODY_GEOMS = tuple(f"{side}_{arm}" for side in ("left", "right") for arm in ARM_PARTS) + (
    "torso",
    "shoulders",
    "pelvis",
)
BODY = "body"
TRUNK_GEOMS = ("torso", "shoulders", "pelvis", "left_thigh", "right_thigh")

_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0


@dataclass(frozen=True)
class CollisionConfig:
    """Settings of the collision model.

    Attributes:
        active_distance_m: Default activation distance d_a [m] (> 0): pairs closer than this
            are returned with their Jacobians.
        cull_margin_m: Slack added to the bounding-sphere test [m] (>= 0); the spheres bound
            the shapes, so any margin keeps every pair inside d_a; it covers rounding only.
        sole_rounding_m: Swept-sphere radius of the sole boxes [m] (>= 0, below the boxes'
            half-thickness); 0 keeps MuJoCo's sharp boxes.
        walkable_skin_m: The feet (foot, toe and ankle geoms, `FEET_PARTS`) meet a
            walkable box as the box with its top lowered by this [m] (>= 0;
            `robot.collision_geometry.feet_proxy`). Its default equals the control law's
            default activation distance d_a (0.05 m; a separate setting: change both
            together), so a sole resting on the top, or coming down onto it, is not pushed
            off it, while the risers below still push. The shank, thigh and body geoms
            meet the whole box. Distances of proxy pairs (and the recording's lines) are to
            the lowered top, reported under the box's name.
        gjk_tolerance: Convergence tolerance of coal's GJK/EPA for the shape pairs without
            closed-form distances (box, cylinder, convex) [m].
    """

    active_distance_m: float = 0.05
    cull_margin_m: float = 0.01
    sole_rounding_m: float = 0.0
    walkable_skin_m: float = 0.05
    gjk_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        if not self.active_distance_m > 0.0:
            raise RobotError(f"active_distance_m must be > 0, got {self.active_distance_m}")
        if not self.cull_margin_m >= 0.0:
            raise RobotError(f"cull_margin_m must be >= 0, got {self.cull_margin_m}")
        if not self.sole_rounding_m >= 0.0:
            raise RobotError(f"sole_rounding_m must be >= 0, got {self.sole_rounding_m}")
        if not self.walkable_skin_m >= 0.0:
            raise RobotError(f"walkable_skin_m must be >= 0, got {self.walkable_skin_m}")
        if not self.gjk_tolerance > 0.0:
            raise RobotError(f"gjk_tolerance must be > 0, got {self.gjk_tolerance}")


class DistanceResult(NamedTuple):
    """The pairs inside the activation distance after one :meth:`CollisionModel.compute`.

    The arrays are views into the model's buffers: valid until the next `compute` call on the
    same model; copy what must be kept. k is the number of active pairs, in pair order.

    Attributes:
        pair_index: Index of each pair in `CollisionModel.pair_names` (k,).
        names: (object 1, object 2) geometry names; object 1 is the robot geom.
        distance_m: Signed distance d [m] (k,), negative when penetrating.
        p1: Witness point on object 1, world [m] (k, 3).
        p2: Witness point on object 2, world [m] (k, 3).
        normal: Unit normal from object 1 to object 2, world (k, 3); d grows along it.
        J_d: dd/dq w.r.t. pinocchio's v (k, nv): normal^T (J_p2 - J_p1).
        min_distance_m: Per group ("env", "self"), the smallest distance over the requested
            pairs of that group [m], clamped at the cull distance d_a + cull margin: exact
            below it; equal to it means "no pair closer" (a lower bound). inf when no pair
            of the group was requested.
        n_candidates: Pairs that passed the bounding-sphere cull (narrowphase calls).
    """

    pair_index: np.ndarray
    names: tuple[tuple[str, str], ...]
    distance_m: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    normal: np.ndarray
    J_d: np.ndarray
    min_distance_m: dict[str, float]
    n_candidates: int

    @property
    def n_active(self) -> int:
        """k, the number of pairs closer than the activation distance."""
        return int(self.pair_index.size)


class CollisionModel:
    """Signed distances and distance Jacobians between Lola's SSVs and the scene.

    One instance per thread of integration (it owns the `GeometryData` and the buffers).

    Args:
        pin_model: Lola's pinocchio model (`robot.kinematics.load_pin_model()`).
        scene: The obstacle course; None for the robot alone (self pairs only).
        config: Settings, see :class:`CollisionConfig`.
    """

    def __init__(
        self,
        pin_model: pin.Model,
        scene: Scene | None = None,
        config: CollisionConfig = CollisionConfig(),
    ) -> None:
        self.config = config
        self.model = pin_model
        self.geom_model = gm = pin.GeometryModel()
        bounds = CullBounds()
        mj = load_model()
        collision_geoms = [
            g for g in range(mj.ngeom) if mj.geom_contype[g] | mj.geom_conaffinity[g]
        ]
        self._robot_body = add_robot_geometries(
            gm, pin_model, mj, collision_geoms, float(config.sole_rounding_m), bounds
        )
        self.robot_geometry_names: tuple[str, ...] = tuple(self._robot_body)
        self._n_robot = len(self.robot_geometry_names)
        obstacles = scene.obstacles if scene is not None else ()
        self._obstacles, self._feet_proxies = add_obstacles(
            gm, obstacles, self._robot_body, bounds, float(config.walkable_skin_m)
        )
        self.obstacle_names: tuple[str, ...] = tuple(self._obstacles)
        names = [g.name for g in gm.geometryObjects]
        # a proxy's pairs are reported under its obstacle's name
        names = [n.removesuffix(FEET_PROXY_SUFFIX) for n in names]
        self._proxy_gids = [
            i for i, g in enumerate(gm.geometryObjects) if g.name.endswith(FEET_PROXY_SUFFIX)
        ]
        self._gid = {g.name: i for i, g in enumerate(gm.geometryObjects)}
        pairs, n_leg_env, n_env = self._pair_list(mj, collision_geoms)
        for g1, g2, _ in pairs:
            gm.addCollisionPair(pin.CollisionPair(g1, g2))
        self.geom_data = gm.createData()
        # a live view of the geoms' world poses (updateGeometryPlacements writes them)
        self._placements = placement_view(self.geom_data.oMg)
        self._configure_requests()
        self.n_pairs = len(pairs)
        self.pair_names: tuple[tuple[str, str], ...] = tuple(
            (names[g1], names[g2]) for g1, g2, _ in pairs
        )
        self._pair_arrays(pairs, n_leg_env, n_env, bounds)
        self._allocate()
        # compiles (or loads) the cull's kernel now rather than inside a step's clock
        self._broadphase(self.selection(ALL), self.config.cull_margin_m)

    # ------------------------------------------------------------------ construction helpers

    def _pair_list(self, mj: mujoco.MjModel, collision_geoms: list[int]):
        """(geom 1, geom 2, group) of every pair (env pairs first: the legs', then the upper
        body's), and where the leg and the env pairs end."""
        gid = self._gid
        legs = {side: [f"{side}_{p}" for p in LEG_PARTS] for side in SIDES}
        pairs: list[tuple[int, int, int]] = []
        feet = {f"{side}_{part}" for side in SIDES for part in FEET_PARTS}
        for leg_geom in legs["left"] + legs["right"]:
            for obstacle in self.obstacle_names:
                if leg_geom in feet and obstacle in self._feet_proxies:
                    proxy = self._feet_proxies[obstacle]  # a walkable box: its proxy
                    if proxy is not None:
                        pairs.append((gid[leg_geom], gid[proxy], 0))
                    continue
                pairs.append((gid[leg_geom], gid[obstacle], 0))
        n_leg_env = len(pairs)
        for body_geom in BODY_GEOMS:
            for obstacle in self.obstacle_names:
                pairs.append((gid[body_geom], gid[obstacle], 0))
        n_env = len(pairs)
        adjacent = self._adjacent_body_names(mj, collision_geoms)
        self_candidates = [(a, b) for a in legs["left"] for b in legs["right"]]
        self_candidates += [
            (f"{side}_{arm}", other) for side in SIDES for arm in ARM_PARTS for other in TRUNK_GEOMS
        ]
        for a, b in self_candidates:
            ba, bb = self._robot_body[a], self._robot_body[b]
            if ba != bb and frozenset((ba, bb)) not in adjacent:
                pairs.append((gid[a], gid[b], 1))
        return pairs, n_leg_env, n_env

    def _configure_requests(self) -> None:
        for request in self.geom_data.distanceRequests:
            request.gjk_tolerance = self.config.gjk_tolerance
            request.epa_tolerance = self.config.gjk_tolerance
            request.enable_signed_distance = True
            # pinocchio warm-starts GJK from the pair's previous result; for penetrating
            # curved shapes EPA then lands on different local depths from call to call (seen:
            # -0.053 and -0.174 m for the same poses). Same input, same distance instead.
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                request.enable_cached_gjk_guess = False

    def _pair_arrays(self, pairs, n_leg_env: int, n_env: int, bounds: CullBounds) -> None:
        """Pair indices, groups, supports and cull bounds as arrays."""
        gm, n_pairs = self.geom_model, self.n_pairs
        self._g1 = np.array([p[0] for p in pairs], dtype=np.intp)
        self._g2 = np.array([p[1] for p in pairs], dtype=np.intp)
        self._group = np.array([p[2] for p in pairs], dtype=np.intp)
        is_body = np.zeros(n_pairs, dtype=bool)
        is_body[n_leg_env:n_env] = True
        self._group_masks = {
            ENV: (self._group == 0) & ~is_body,
            SELF: self._group == 1,
            BODY: is_body,
            ALL: np.ones(n_pairs, dtype=bool),
        }
        parent_joint = np.array([g.parentJoint for g in gm.geometryObjects], dtype=np.intp)
        self._j1 = parent_joint[self._g1]
        self._j2 = parent_joint[self._g2]
        radii_arr = np.array(bounds.radii)
        # Columns of v that move each joint (supports), as 0/1 floats: (njoints, nv).
        self._support = joint_supports(self.model)
        # Geometry centres in the world (obstacles: kept; robot: read per call).
        self._centre_local = np.array(bounds.centres_local).reshape(-1, 3)
        self._box_half = np.array(bounds.box_halves, dtype=float).reshape(-1, 3)  # (ngeoms, 3)
        self._box_radius = np.array(bounds.box_radii, dtype=float)  # (ngeoms,) [m]
        self._centres = np.zeros((gm.ngeoms, 3))
        self._rotations = np.tile(np.eye(3), (gm.ngeoms, 1, 1))  # robot geoms: per call
        self._yaw_rotation: dict[str, tuple[float, np.ndarray]] = {}  # set_obstacle_pose's
        for name in self.obstacle_names:
            self._update_obstacle_centre(self._gid[name])
        for g in self._proxy_gids:  # static, as walkable boxes are
            self._update_obstacle_centre(g)
        self._table = PairTable(
            g1=self._g1,
            g2=self._g2,
            rsum=radii_arr[self._g1] + radii_arr[self._g2],
            half=np.array(bounds.halves).reshape(-1, 3),  # (ngeoms, 3) [m]
            n_robot=self._n_robot,
            ngeoms=gm.ngeoms,
            env=self._group_masks[ENV],
            self_=self._group_masks[SELF],
        )
        self._selections: dict[object, PairSelection] = {}  # per pair group / mask

    def _allocate(self) -> None:
        """Preallocated buffers (k <= n_pairs rows are used per call)."""
        n_pairs, nv = self.n_pairs, self.model.nv
        # S(j2) - S(j1) per pair: +1 on the columns moving only object 2, -1 only object 1
        self._support_difference = self._support[self._j2] - self._support[self._j1]
        self._group_list = self._group.tolist()
        self._idx = np.empty(n_pairs, dtype=np.intp)
        self._dist = np.empty(n_pairs)
        self._pts = np.empty((n_pairs, 2, 3))  # witness points p1, p2 [m]
        self._n = np.empty((n_pairs, 3))
        self._w = np.empty((n_pairs, 6))  # [n; p1 x n]
        self._s = np.empty((n_pairs, nv))
        self._jd = np.empty((n_pairs, nv))
        # the arrays of a result without active pairs (empty views, the same at every call)
        self._empty = (self._idx[:0], self._dist[:0], self._pts[:0, 0], self._pts[:0, 1],
                       self._n[:0], self._jd[:0])  # fmt: skip

    @staticmethod
    def _adjacent_body_names(mj: mujoco.MjModel, geoms: list[int]) -> set[frozenset[str]]:
        def body(b: int) -> str:
            return mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b)

        pairs = adjacent_bodies(mj, np.array(geoms, dtype=int))
        return {frozenset((body(a), body(b))) for a, b in pairs}

    def selection(self, pairs: str | np.ndarray | PairSelection) -> PairSelection:
        """The cull data of a pair group or boolean mask (built on first use, cached), to pass
        as `pairs` to :meth:`compute` without its lookup (a caller that asks the same pairs
        at every tick); a PairSelection is returned as it is."""
        if isinstance(pairs, PairSelection):
            return pairs
        if isinstance(pairs, str):
            key: object = pairs
            if key not in self._group_masks:
                raise RobotError(
                    f"unknown pairs {pairs!r}; valid: {(ENV, SELF, BODY, ALL)} or a boolean mask"
                )
        else:
            pairs = np.asarray(pairs)
            if pairs.dtype != bool or pairs.shape != (self.n_pairs,):
                raise RobotError(
                    f"pair mask must be boolean of shape ({self.n_pairs},), got "
                    f"{pairs.dtype} {pairs.shape}"
                )
            key = pairs.tobytes()
        sel = self._selections.get(key)
        if sel is None:
            if len(self._selections) > 64:
                self._selections.clear()
            mask = self._group_masks[pairs] if isinstance(pairs, str) else pairs.copy()
            sel = PairSelection(self._table, mask)
            self._selections[key] = sel
        return sel

    def _update_obstacle_centre(self, g: int) -> None:
        placement = self.geom_model.geometryObjects[g].placement
        self._centres[g] = placement.rotation @ self._centre_local[g] + placement.translation
        self._rotations[g] = placement.rotation

    # ------------------------------------------------------------------ public queries

    def pair_mask(self, group: str = ENV, side: str | None = None) -> np.ndarray:
        """Boolean mask (n_pairs,) of a pair group, optionally only one leg's env pairs.

        Args:
            group: "env", "self" or "all".
            side: With group "env": "left" or "right" keeps that leg's pairs (the swing leg).
        """
        if group not in self._group_masks:
            raise RobotError(
                f"unknown pair group {group!r}; valid groups: {(ENV, SELF, BODY, ALL)}"
            )
        mask = self._group_masks[group].copy()
        if side is not None:
            if group != ENV:
                raise RobotError(f"side selects env pairs only, got group {group!r}")
            if side not in SIDES:
                raise RobotError(f"unknown side {side!r}; valid sides: {SIDES}")
            on_side = np.array([a.startswith(f"{side}_") for a, _ in self.pair_names])
            mask &= on_side
        return mask

    def set_obstacle_pose(self, name: str, pos: np.ndarray, yaw: float) -> None:
        """Move an obstacle to centre `pos` [m] (world) and `yaw` [rad] about world z.

        The pose means what it means in the scene file (`Obstacle.pos`, `Obstacle.yaw`; a
        cylinder's or capsule's axis keeps its scene value before the yaw).
        """
        if name not in self._obstacles:
            raise KeyError(f"no obstacle named '{name}'; obstacles: {list(self.obstacle_names)}")
        g = self._gid[name]
        # a moving obstacle keeps its yaw: its rotation is built once, not every tick
        yaw = float(yaw)
        cached = self._yaw_rotation.get(name)
        if cached is None or cached[0] != yaw:
            cached = (yaw, obstacle_rotation(self._obstacles[name], yaw))
            self._yaw_rotation[name] = cached
        self.geom_model.geometryObjects[g].placement = pin.SE3(
            cached[1], np.asarray(pos, dtype=float)
        )
        self._update_obstacle_centre(g)

    def compute(
        self,
        q: np.ndarray,
        data_pin: pin.Data,
        *,
        active_distance_m: float | None = None,
        pairs: str | np.ndarray | PairSelection = ENV,
        cull: bool = True,
    ) -> DistanceResult:
        """Signed distances and Jacobians of the requested pairs closer than d_a.

        Assumes forward kinematics and `pin.computeJointJacobians(model, data_pin, q)` have
        run on `data_pin` at `q` (the control law's `kinematics(q)` does both); neither is
        redone here, and `q` itself is not read.

        Args:
            q: Configuration (nq,) the kinematics were computed at (documentation only).
            data_pin: pinocchio data with `oMi` and the WORLD joint Jacobians `J` at q.
            active_distance_m: Activation distance d_a [m]; default `config.active_distance_m`.
            pairs: "env", "self", "all", a boolean mask (n_pairs,) (see :meth:`pair_mask`) or
                its :meth:`selection`.
            cull: False skips the bounding-sphere cull (every requested pair is computed).

        Returns:
            The pairs with d < d_a, see :class:`DistanceResult`.
        """
        del q
        d_a = self.config.active_distance_m if active_distance_m is None else active_distance_m
        return self.distances(data_pin, d_a, self.selection(pairs), cull)

    def distances(
        self, data_pin: pin.Data, d_a: float, sel: PairSelection, cull: bool = True
    ) -> DistanceResult:
        """:meth:`compute` for a resolved selection and activation distance d_a [m] (the
        control law's call at every tick and prediction sample, without the lookups)."""
        d_cull = float(d_a) + self.config.cull_margin_m
        pin.updateGeometryPlacements(self.model, data_pin, self.geom_model, self.geom_data)
        if not sel.pairs_list:
            candidates = []
        elif cull:
            candidates = self._broadphase(sel, d_cull)
        else:
            candidates = sel.pairs_list
        if not candidates:  # nothing near: what the narrowphase would give, without it
            idx, dist, p1, p2, normal, J_d = self._empty
            return DistanceResult(
                pair_index=idx, names=(), distance_m=dist, p1=p1, p2=p2, normal=normal, J_d=J_d,
                min_distance_m={
                    ENV: d_cull if sel.asked[0] else np.inf,
                    SELF: d_cull if sel.asked[1] else np.inf,
                },
                n_candidates=0,
            )  # fmt: skip
        active, min_distance = self._narrowphase(candidates, d_a, d_cull)
        k = len(active)
        J_d = self._jacobians(k, data_pin)
        return DistanceResult(
            pair_index=self._idx[:k],
            names=tuple([self.pair_names[p] for p in active]),
            distance_m=self._dist[:k],
            p1=self._pts[:k, 0],
            p2=self._pts[:k, 1],
            normal=self._n[:k],
            J_d=J_d,
            min_distance_m={
                ENV: min_distance[0] if sel.asked[0] else np.inf,
                SELF: min_distance[1] if sel.asked[1] else np.inf,
            },
            n_candidates=len(candidates),
        )

    def _broadphase(self, sel: PairSelection, d_cull: float) -> list[int]:
        """The selection's pairs whose bounds come closer than d_cull [m]: the robot geom's
        bounding sphere against the other's box bound, then both geoms' tight boxes
        (`robot/broadphase_kernel.py`)."""
        # robot primitives are centred on their placement: the kernel reads the live views
        n = close_pairs(self._centres, self._rotations, sel.robot_geoms, self._placements,
                        sel.geoms, self._table.half, sel.threshold(d_cull), self._box_half,
                        self._box_radius, d_cull, sel.close)  # fmt: skip
        if not n:
            return []
        return sel.pairs[sel.close].tolist()

    def _narrowphase(self, candidates: list[int], d_a: float, d_cull: float):
        """Distances of the candidates; the active ones (d < d_a) into the buffers. Returns
        their pair indices and the smallest distance per group (env, self), clamped at
        d_cull [m]."""
        gm, gd = self.geom_model, self.geom_data
        group_of = self._group_list
        min_distance = [d_cull, d_cull]
        active: list[int] = []
        dists: list[float] = []
        p1s: list[np.ndarray] = []
        p2s: list[np.ndarray] = []
        normals: list[np.ndarray] = []
        compute_distance = pin.computeDistance
        for p in candidates:
            res = compute_distance(gm, gd, p)
            d = res.min_distance
            g = group_of[p]
            if d < min_distance[g]:
                min_distance[g] = d
            if d < d_a:
                active.append(p)
                dists.append(d)
                p1s.append(res.getNearestPoint1())
                p2s.append(res.getNearestPoint2())
                normals.append(res.normal)
        k = len(active)
        if k:
            self._idx[:k] = active
            self._dist[:k] = dists
            self._pts[:k, 0] = p1s
            self._pts[:k, 1] = p2s
            self._n[:k] = normals
        return active, min_distance

    def _jacobians(self, k: int, data_pin: pin.Data) -> np.ndarray:
        """J_d (k, nv) of the k active pairs (module docstring):
        J_d = [n; p1 x n]^T data.J * (S(j2) - S(j1))."""
        J_d = self._jd[:k]
        if k:
            n, pts = self._n, self._pts
            w = self._w[:k]
            w[:, :3] = n[:k]
            np.einsum("ijk,aj,ak->ai", _LEVI_CIVITA, pts[:k, 0], n[:k], out=w[:, 3:])
            np.matmul(w, data_pin.J, out=J_d)  # data.J: (6, nv) WORLD joint Jacobians
            s = self._s[:k]
            np.take(self._support_difference, self._idx[:k], axis=0, out=s)
            np.multiply(J_d, s, out=J_d)
        return J_d
