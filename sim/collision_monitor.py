"""Collisions of Lola with obstacles, with itself and with the floor, found from geometry.

MuJoCo's contact list only holds pairs that its contact filter lets through (contype,
conaffinity, `<exclude>`, parent-child). This monitor does not look at it: it measures signed
distances between collision geoms itself, every control tick, with `mujoco.mj_geomDistance`.

What counts as a collision (a signed distance below zero at a tick):
- every robot collision geom against every obstacle geom;
- every robot collision geom against every robot collision geom of a non-adjacent body.
  Two bodies are adjacent when they are the same body, parent and child, excluded by the
  MJCF's `<contact><exclude>`, or joined through a chain of bodies that carry no collision geom
  of their own (pelvis and thigh via the two hip links, shank and foot via the ankle link,
  torso and upper arm via the shoulder link, torso and pelvis, torso and head);
- every robot collision geom except the soles and toes (`FLOOR_CONTACT_GEOMS`) against the
  floor; these entries name the floor as `other_geom`.

Exemption (a sole standing on something): a contact between a sole or toe geom
(`FLOOR_CONTACT_GEOMS`) and a walkable obstacle (:attr:`scenes.Obstacle.walkable`: a
platform's top, a stair's tread or landing) is not a collision when both hold:
  1. the contact normal (from `mj_geomDistance`'s `fromto`) is within `stand_max_tilt_rad` of
     vertical, and
  2. the lowest point of the sole box is no lower than the obstacle's highest point minus
     `stand_tolerance_m`.
So a sole resting on a platform's top face (penetrating it by up to the tolerance) is
standing; a sole pushed into a platform's side, or sunk deeper than the tolerance into it, is
a collision, and so is a sole on top of any obstacle that is not walkable (a bar, a post).
For a penetration too shallow to give a normal (below 1e-9 m) only rule 2 is used.

Contact episodes: per pair, an episode starts at the first tick whose distance is below zero
(and not exempt) and ends at the first tick where it is not. Each episode gives one
`Collision`, stamped with its onset time and carrying the deepest penetration seen during it.

Culling: a pair gets an exact distance only when the bounding spheres of its geoms
(`model.geom_rbound`) come closer than a margin (for the floor, a geom's bounding sphere
against the plane; for obstacles, closer than `clearance_range_m`, which also gives the
clearance), and then their tight boxes too (the compiled cull of
`sim/monitor_cull_kernel.py`, one call per tick).
Meshes are measured against their convex hull, as MuJoCo's collision functions do.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robot.adjacency import adjacent_bodies
from robot.model import CONTROL_PERIOD_S, FLOOR_CONTACT_GEOMS
from sim.monitor_cull_kernel import cull_pairs, geom_boxes
from sim.scene_builder import FLOOR_GEOM, SceneModel

_GEOM = mujoco.mjtGeom
_NORMAL_MIN_DEPTH_M = 1e-9
FLOOR_NAME = FLOOR_GEOM  # `other_geom` of floor contacts


@dataclass(frozen=True)
class Collision:
    """One contact episode between a robot geom and an obstacle, robot or floor geom.

    Attributes:
        time_s: Onset time [s]: the first tick with a signed distance below zero.
        robot_geom: Robot collision geom (name as in `lola.xml`).
        other_geom: Obstacle name, the other robot geom (self-collision) or "floor".
        depth_m: Deepest penetration during the episode [m], positive; so far if ongoing.
        point_world: Midpoint of the penetration segment at the deepest tick, world [m].
        end_time_s: First tick at which the pair no longer penetrated [s]; None if ongoing.
    """

    time_s: float
    robot_geom: str
    other_geom: str
    depth_m: float
    point_world: tuple[float, float, float]
    end_time_s: float | None = None


class _Episode:
    __slots__ = ("time_s", "pair", "depth_m", "point_world", "end_time_s")

    def __init__(self, time_s: float, pair: int, depth_m: float, point: np.ndarray) -> None:
        self.time_s = time_s
        self.pair = pair
        self.depth_m = depth_m
        self.point_world = (float(point[0]), float(point[1]), float(point[2]))
        self.end_time_s: float | None = None


def _lowest_z_box(xpos: np.ndarray, xmat: np.ndarray, size: np.ndarray) -> float:
    """Lowest world z [m] of a box geom (centre `xpos`, row-major `xmat` (9,), half sizes)."""
    return float(xpos[2] - abs(xmat[6]) * size[0] - abs(xmat[7]) * size[1] - abs(xmat[8]) * size[2])


def geom_top_z(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """Highest world z [m] of a geom as it stands in `data` (a mesh: of its vertices)."""
    c = data.geom_xpos[geom]
    r = data.geom_xmat[geom]  # (9,) row-major; row 2 maps local axes to world z
    s = model.geom_size[geom]
    kind = model.geom_type[geom]
    if kind == _GEOM.mjGEOM_BOX:
        return float(c[2] + abs(r[6]) * s[0] + abs(r[7]) * s[1] + abs(r[8]) * s[2])
    if kind == _GEOM.mjGEOM_SPHERE:
        return float(c[2] + s[0])
    if kind == _GEOM.mjGEOM_CAPSULE:
        return float(c[2] + abs(r[8]) * s[1] + s[0])
    if kind == _GEOM.mjGEOM_CYLINDER:
        return float(c[2] + abs(r[8]) * s[1] + s[0] * np.sqrt(max(0.0, 1.0 - r[8] ** 2)))
    if kind == _GEOM.mjGEOM_ELLIPSOID:
        return float(c[2] + np.sqrt((r[6] * s[0]) ** 2 + (r[7] * s[1]) ** 2 + (r[8] * s[2]) ** 2))
    if kind == _GEOM.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        adr, num = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        verts = model.mesh_vert[adr : adr + num]  # (num, 3) in the geom frame
        return float(c[2] + np.max(verts @ r[6:9]))
    return float(c[2] + model.geom_rbound[geom])


def _check_options(
    margin_m: float, clearance_range_m: float, stand_tolerance_m: float, stand_max_tilt_rad: float
) -> None:
    """The monitor's options as `CollisionMonitor` documents them (the project's own values)."""
    for name, value in (("margin_m", margin_m), ("stand_tolerance_m", stand_tolerance_m)):
        if not value >= 0.0:
            raise ValueError(f"{name} must be >= 0, got {value}")
    if not clearance_range_m > 0.0:
        raise ValueError(f"clearance_range_m must be > 0, got {clearance_range_m}")
    if not 0.0 <= stand_max_tilt_rad <= np.pi / 2:
        raise ValueError(f"stand_max_tilt_rad must lie in [0, pi/2], got {stand_max_tilt_rad}")


def _check_floor_plane(model: mujoco.MjModel, floor: int) -> None:
    """The floor geom is a plane of the world body (as `compile_scene` builds it)."""
    body, kind = model.geom_bodyid[floor], model.geom_type[floor]
    if body != 0 or kind != _GEOM.mjGEOM_PLANE:
        raise ValueError(
            f"floor geom {floor} must be a plane of the world body, got a "
            f"{_GEOM(kind).name} on body {body}"
        )


class CollisionMonitor:
    """Collision episodes, obstacle clearance and floor touches of Lola, tick by tick.

    Call `update(t_s, data)` at every control tick after `mj_forward`/`mj_step`; it uses
    `data.geom_xpos`/`geom_xmat` as they stand.

    Args:
        scene_model: The compiled scene (`sim.scene_builder.compile_scene`).
        margin_m: Bounding-sphere margin of the cull for collision pairs [m] (>= 0).
        clearance_range_m: Distances to obstacles below this are measured exactly for
            `min_clearance_m` [m] (> 0); beyond it only a bounding-sphere lower bound is kept.
        stand_tolerance_m: How far a sole may sink below an obstacle's top and still stand on
            it [m] (>= 0).
        stand_max_tilt_rad: Largest angle between the contact normal and vertical for a sole
            to stand on an obstacle [rad] (in [0, pi/2]).
    """

    def __init__(
        self,
        scene_model: SceneModel,
        *,
        margin_m: float = 0.002,
        clearance_range_m: float = 0.10,
        stand_tolerance_m: float = 0.005,
        stand_max_tilt_rad: float = np.radians(30.0),
    ) -> None:
        _check_options(margin_m, clearance_range_m, stand_tolerance_m, stand_max_tilt_rad)
        self._model = scene_model.model
        self._clearance_range_m = float(clearance_range_m)
        self._stand_tolerance_m = float(stand_tolerance_m)
        self._stand_min_cos = float(np.cos(stand_max_tilt_rad))
        self._floor = int(scene_model.floor_geom_id)
        robot = [int(g) for g in scene_model.robot_geom_ids]
        obstacles = [int(g) for g in scene_model.obstacle_geom_ids]
        self._obstacle_names = [scene_model.geom_name(g) for g in obstacles]
        soles = {g for g in robot if scene_model.geom_name(g) in FLOOR_CONTACT_GEOMS}
        self._init_pairs(scene_model, robot, obstacles, soles, float(margin_m))
        self._init_floor(robot, soles, float(margin_m))
        self._init_buffers(robot + obstacles)
        self.reset()

    def _init_pairs(
        self,
        scene_model: SceneModel,
        robot: list[int],
        obstacles: list[int],
        soles: set[int],
        margin: float,
    ) -> None:
        """The pair tables and the cull distances of the robot x robot and robot x obstacle
        pairs, and the floor pairs' geoms and names.

        Pairs are cells (j, i) of an (nx, nx) matrix over the geoms x = robot geoms, then
        obstacles (scene order), with i a robot geom: robot x robot for i < j < nr, robot x
        obstacle for j >= nr. A pair's id is its flat index j * nx + i; the floor pair of
        robot geom i has id nx * nx + i.
        """
        model = self._model
        adjacent = adjacent_bodies(model, scene_model.robot_geom_ids)
        walkable = [o.walkable for o in scene_model.scene.obstacles]  # scene order
        nr, no = len(robot), len(obstacles)
        nx = nr + no
        self._nr, self._no, self._nx = nr, no, nx
        geoms = robot + obstacles
        n_pairs = nx * nx + nr
        self._cull = np.full((nx, nx), -np.inf)  # gap [m] below which a pair is measured
        self._g1 = [0] * n_pairs
        self._g2 = [0] * n_pairs
        self._names: list[tuple[str, str]] = [("", "")] * n_pairs
        self._distmax = [max(margin, 1e-3)] * n_pairs
        self._obstacle_of = [-1] * n_pairs  # obstacle index of a robot x obstacle pair
        self._sole_vs_obstacle = [False] * n_pairs
        self._self_pairs: list[int] = []
        for i, ga in enumerate(robot):
            for j, gb in enumerate(geoms):
                f = j * nx + i
                self._g1[f], self._g2[f] = ga, gb
                self._names[f] = (scene_model.geom_name(ga), scene_model.geom_name(gb))
                if j < nr:
                    ba, bb = int(model.geom_bodyid[ga]), int(model.geom_bodyid[gb])
                    if j > i and ba != bb and (min(ba, bb), max(ba, bb)) not in adjacent:
                        self._cull[j, i] = margin
                        self._self_pairs.append(f)
                else:
                    self._cull[j, i] = max(margin, self._clearance_range_m)
                    self._distmax[f] = self._clearance_range_m
                    self._obstacle_of[f] = j - nr
                    self._sole_vs_obstacle[f] = ga in soles and walkable[j - nr]
            f = nx * nx + i
            self._g1[f], self._g2[f] = ga, self._floor
            self._names[f] = (scene_model.geom_name(ga), FLOOR_NAME)
        rbound = model.geom_rbound[geoms]
        self._rsum = rbound[:, None] + rbound[None, :]  # (nx, nx)
        self._cull_geoms = np.array(geoms, dtype=np.intp)  # model geom of index i
        self._self_margin = float(margin)
        self._obstacle_reach_m = max(float(margin), self._clearance_range_m)
        self._box_half, self._box_radius = geom_boxes(model, geoms)
        # squared centre distance below which a pair is measured (-inf: not a pair)
        self._cull2 = np.where(np.isfinite(self._cull), (self._rsum + self._cull) ** 2, -np.inf)

    def _init_floor(self, robot: list[int], soles: set[int], margin: float) -> None:
        """The floor plane's normal (read from the model once: it is static) and, per robot
        geom, the height of its centre [m] below which its floor pair is measured."""
        model = self._model
        self._floor_normal = np.array([0.0, 0.0, 1.0])
        self._floor_cull = np.full(len(robot), -np.inf)  # -inf: never (soles, toes, no floor)
        if self._floor < 0:
            return
        _check_floor_plane(model, self._floor)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, model.geom_quat[self._floor])
        self._floor_normal = mat[[2, 5, 8]].copy()  # the plane's local z in world
        offset = float(model.geom_pos[self._floor] @ self._floor_normal)
        for i, g in enumerate(robot):
            if g not in soles:
                self._floor_cull[i] = offset + model.geom_rbound[g] + margin

    def _init_buffers(self, geoms: list[int]) -> None:
        """Preallocated arrays for the vectorised cull (nothing is allocated per tick)."""
        nr, no, nx = self._nr, self._no, self._nx
        self._geoms = np.array(geoms, dtype=np.intp)  # (nx,)
        self._x = np.empty((nx, 3))  # geom centres, world [m]
        self._gram = np.empty((nx, nx))  # Gram matrix of the centres [m^2]
        self._found = np.empty(nx * nx + nr, dtype=np.intp)  # the cull's pair ids
        self._height = np.empty(nr)  # robot geom centres above the floor plane (+ offset)
        self._floor_mask = np.empty(nr, dtype=bool)
        self._tick_clearance = np.empty(no)
        self._fromto = np.zeros(6)
        ngeom = self._model.ngeom
        cull_pairs(np.zeros((nx, nx)), self._cull2, self._rsum, nr, self._cull_geoms,
                   np.zeros((ngeom, 3)), np.zeros((ngeom, 9)), self._box_half,
                   self._box_radius, 0.0, 0.0, 0.0, False, self._floor_normal, self._floor_cull,
                   self._found, self._tick_clearance)  # compiles (or loads) it now

    # ---------------------------------------------------------------- state

    def reset(self) -> None:
        """Forget all episodes and clearances (for a new episode with the same scene)."""
        self._episodes: list[_Episode] = []
        self._active: dict[int, _Episode] = {}
        #: Robot geoms other than soles and toes inside the floor at the last `update` (the
        #: pairs it measured anyway: the episode's fall check reads them, not a second pass).
        self.floor_touching: list[str] = []
        self._min_clearance = np.full(len(self._obstacle_names), np.inf)

    @property
    def collisions(self) -> list[Collision]:
        """One entry per pair and contact episode, in onset order, ongoing ones included."""
        return [
            Collision(
                time_s=e.time_s,
                robot_geom=self._names[e.pair][0],
                other_geom=self._names[e.pair][1],
                depth_m=e.depth_m,
                point_world=e.point_world,
                end_time_s=e.end_time_s,
            )
            for e in self._episodes
        ]

    @property
    def min_clearance_m(self) -> dict[str, float]:
        """Per obstacle, the smallest robot-obstacle distance over all updates so far [m].

        Exact (to the collision geometry) below `clearance_range_m`; a value at or above it is
        a lower bound. Negative while penetrating; a sole standing on an obstacle counts as 0.
        inf before the first update.
        """
        return {n: float(c) for n, c in zip(self._obstacle_names, self._min_clearance, strict=True)}

    @property
    def self_collision_pairs(self) -> list[tuple[str, str]]:
        """The robot geom pairs checked for self-collision (non-adjacent bodies)."""
        return [self._names[f] for f in self._self_pairs]

    # ---------------------------------------------------------------- per tick

    def update(self, t_s: float, data: mujoco.MjData) -> None:
        """Measure the candidate pairs at time `t_s` [s] and advance the contact episodes."""
        model = self._model
        no = self._no
        candidates = self._candidates(data)
        tick_clearance = self._tick_clearance  # the bounding spheres' gaps, from the cull
        if no:
            np.maximum(tick_clearance, self._clearance_range_m, out=tick_clearance)
        g1, g2, distmax, obstacle_of = self._g1, self._g2, self._distmax, self._obstacle_of
        fromto = self._fromto
        touched: list[int] = []
        floor_base, floor_touching = self._nx * self._nx, []
        for f in candidates:
            dist = mujoco.mj_geomDistance(model, data, g1[f], g2[f], distmax[f], fromto)
            if f >= floor_base and dist < 0.0:
                floor_touching.append(self._names[f][0])
            k = obstacle_of[f]
            if k >= 0:
                if dist < 0.0 and self._sole_vs_obstacle[f] and self._stands_on(data, f, dist):
                    dist = 0.0
                if dist < tick_clearance[k]:
                    tick_clearance[k] = dist
            if dist < 0.0:
                touched.append(f)
                self._contact(t_s, f, -dist, fromto)
        if no:
            np.minimum(self._min_clearance, tick_clearance, out=self._min_clearance)
        self.floor_touching = floor_touching
        if len(touched) != len(self._active):
            touched_set = set(touched)
            for f in [f for f in self._active if f not in touched_set]:
                self._active.pop(f).end_time_s = t_s

    def floor_touch(self, data: mujoco.MjData, tolerance_m: float = 0.0) -> list[str]:
        """Robot geoms other than soles and toes closer to the floor than `tolerance_m` now
        (at tolerance 0 and the state of the last :meth:`update`: its `floor_touching`).

        Args:
            data: The state to look at (its `geom_xpos`/`geom_xmat` as they stand).
            tolerance_m: Signed distance [m] below which a geom touches; 0 means penetrating.
        """
        distmax = max(tolerance_m, 1e-3)
        touching = []
        for f in self._floor_candidates(data, max(tolerance_m, 0.0)):
            dist = mujoco.mj_geomDistance(
                self._model, data, self._g1[f], self._floor, distmax, self._fromto
            )
            if dist < tolerance_m:
                touching.append(self._names[f][0])
        return touching

    # ---------------------------------------------------------------- helpers

    def _candidates(self, data: mujoco.MjData, tight: bool = True) -> list[int]:
        """Ids of the pairs to measure: bounding spheres within their cull distance and
        (with `tight`) tight boxes too, and the floor pairs (`sim/monitor_cull_kernel.py`).
        Leaves per obstacle the lower bound of its distance in `_tick_clearance`."""
        x, gram = self._x, self._gram
        np.take(data.geom_xpos, self._geoms, axis=0, out=x, mode="clip")
        np.dot(x, x.T, out=gram)
        n = cull_pairs(gram, self._cull2, self._rsum, self._nr, self._cull_geoms,
                       data.geom_xpos, data.geom_xmat, self._box_half, self._box_radius,
                       self._self_margin, self._obstacle_reach_m, self._clearance_range_m,
                       tight, self._floor_normal, self._floor_cull,
                       self._found, self._tick_clearance)  # fmt: skip
        return self._found[:n].tolist()

    def _floor_candidates(
        self, data: mujoco.MjData, extra_m: float, x: np.ndarray | None = None
    ) -> list[int]:
        """Ids of the floor pairs whose bounding spheres come within `extra_m` + margin."""
        if x is None:
            x = self._x[: self._nr]
            np.take(data.geom_xpos, self._geoms[: self._nr], axis=0, out=x, mode="clip")
        np.dot(x, self._floor_normal, out=self._height)
        if extra_m:
            self._height -= extra_m
        np.less(self._height, self._floor_cull, out=self._floor_mask)
        base = self._nx * self._nx
        return [base + i for i in self._floor_mask.nonzero()[0].tolist()]

    def _stands_on(self, data: mujoco.MjData, f: int, dist: float) -> bool:
        """Whether the sole geom of pair `f` stands on the obstacle's top (module docstring)."""
        if -dist > _NORMAL_MIN_DEPTH_M:
            normal_z = (self._fromto[5] - self._fromto[2]) / dist
            if abs(normal_z) < self._stand_min_cos:
                return False
        sole, obstacle = self._g1[f], self._g2[f]
        lowest = _lowest_z_box(
            data.geom_xpos[sole], data.geom_xmat[sole], self._model.geom_size[sole]
        )
        return lowest >= geom_top_z(self._model, data, obstacle) - self._stand_tolerance_m

    def _contact(self, t_s: float, i: int, depth_m: float, fromto: np.ndarray) -> None:
        episode = self._active.get(i)
        if episode is None:
            point = 0.5 * (fromto[:3] + fromto[3:])
            episode = _Episode(t_s, i, depth_m, point)
            self._active[i] = episode
            self._episodes.append(episode)
        elif depth_m > episode.depth_m:
            point = 0.5 * (fromto[:3] + fromto[3:])
            episode.depth_m = depth_m
            episode.point_world = (float(point[0]), float(point[1]), float(point[2]))


def _benchmark(n_ticks: int = 3000) -> None:
    """Median `update` time: standing among 10 obstacles, then with all 10 beside the legs."""
    import time

    from scenes import parse_scene, scenes_dir
    from sim.scene_builder import compile_scene, reset

    shapes = [
        {"shape": "box", "size": [0.3, 0.3, 0.3]},
        {"shape": "sphere", "radius": 0.12},
        {"shape": "cylinder", "radius": 0.06, "length": 1.0},
        {"shape": "capsule", "radius": 0.05, "length": 0.6, "axis": [0.0, 1.0, 0.0]},
        {"shape": "box", "size": [0.08, 0.7, 0.07]},
    ]
    obstacles = [
        {"name": f"obstacle_{k}", "pos": [1.0 + 0.4 * k, (-1) ** k * 0.6, 0.15], **shapes[k % 5]}
        for k in range(10)
    ]
    scene = parse_scene(
        {
            "start": {"pose": [0.0, 0.0, 0.0]},
            "goal": {"pose": [5.0, 0.0, 0.0], "velocity": 0.3},
            "obstacles": obstacles,
        },
        source="benchmark",
        folder=scenes_dir(),
    )
    sm = compile_scene(scene)
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    monitor = CollisionMonitor(sm)
    times = np.empty(n_ticks)
    n_sub = round(CONTROL_PERIOD_S / sm.model.opt.timestep)  # physics steps per control tick
    for k in range(n_ticks):
        for _ in range(n_sub):
            mujoco.mj_step(sm.model, data)
        t0 = time.perf_counter()
        monitor.update(k * CONTROL_PERIOD_S, data)
        times[k] = time.perf_counter() - t0
    print(
        f"10 obstacles, nothing near, standing: median update {np.median(times) * 1e6:.1f} us "
        f"(p90 {np.percentile(times, 90) * 1e6:.1f} us); collisions {len(monitor.collisions)}"
    )
    # all obstacles 5-14 cm beside the right leg: every robot x obstacle pair measured exactly
    shank = sm.robot_id(mujoco.mjtObj.mjOBJ_GEOM, "right_shank")
    for j, g in enumerate(sm.obstacle_geom_ids):
        mocap = sm.model.body_mocapid[sm.model.geom_bodyid[g]]
        offset = sm.model.geom_rbound[g] + 0.05 + 0.01 * j
        data.mocap_pos[mocap] = data.geom_xpos[shank] + [0.0, -offset, 0.0]
    mujoco.mj_forward(sm.model, data)
    for k in range(n_ticks):
        t0 = time.perf_counter()
        monitor.update(k * CONTROL_PERIOD_S, data)
        times[k] = time.perf_counter() - t0
    print(f"10 obstacles beside the right leg: median update {np.median(times) * 1e6:.1f} us")


if __name__ == "__main__":
    _benchmark()
