# ruff: noqa: E501  (the layout table in the docstring is one row per line)
"""The rerun recording of an episode: one `.rrd` file a person can open and scrub.

Open it with `rerun DIR/recording.rrd`. Two timelines: `sim_time` (a duration, in
simulated seconds) carries everything that happens in the episode; `step` (a sequence, the
index of the walking step) is added to the per-step data. Wall-clock `log_time` and
`log_tick` are switched off, so rows only ever carry simulated time. Units are SI: metres,
newtons, seconds, radians. The world frame is MuJoCo's (right-handed, z up).

Layout (`<name>`: an obstacle's name in the scene file; `<geom>`: a robot collision geom's
name in `lola.xml`; `<block>`: a four-digit block index; `<key>`: a key given to
`EpisodeRecorder.log_step`):

| entity path | archetype | what | units | timeline |
|---|---|---|---|---|
| `world` | ViewCoordinates | right-handed, z up | - | static |
| `world/floor` | LineStrips3D | floor grid, a line every 0.5 m at z = 0 | m | static |
| `world/obstacles/<name>` | Boxes3D (box, yawed), Ellipsoids3D (sphere), Cylinders3D (cylinder: rerun's exact cylinder, no approximation), Capsules3D (capsule), Mesh3D (mesh, with vertex normals); a moving obstacle (`velocity`) also a Transform3D translation v t | the scene's obstacles at their start pose; a moving one displaced by v t | m | static; the translation sim_time |
| `world/robot/<geom>` | static Capsules3D / Ellipsoids3D / Boxes3D (Cylinders3D if a geom is one) in the geom's frame + Transform3D (translation, quaternion) | robot collision geoms posed from geom_xpos, geom_xmat | m | sim_time |
| `world/footsteps` | LineStrips3D | sole outlines of the footholds (-0.08 to +0.18 m along the foot, +-0.06 m across); left blue, right green, step-over orange and wider | m | sim_time |
| `world/plan/com`, `world/plan/left_foot`, `world/plan/right_foot`, `world/plan/cop` | LineStrips3D | planned trajectories of the current step (a 2-D CoP is drawn at z = 0) | m | sim_time, step |
| `world/executed/{com,left_foot,right_foot}/<block>` | LineStrips3D | executed CoM and sole trajectories, growing (see below) | m | sim_time |
| `world/forces/left`, `world/forces/right` | Arrows3D | contact force from the sole site, `force_scale_m_per_n` long per N (1 mm/N) | m | sim_time |
| `world/collisions` | Points3D | all collision points so far (the latest 1000), labelled with the geom pair | m | sim_time |
| `plots/com/{x,y,z}_{ref,meas}` | Scalars (+ static SeriesLines) | CoM reference and measurement | m | sim_time |
| `plots/cop/{x,y}_{ref,meas}` | Scalars (+ static SeriesLines) | CoP reference and measurement | m | sim_time |
| `plots/force/left_z`, `plots/force/right_z` | Scalars (+ static SeriesLines) | vertical contact force of each foot | N | sim_time |
| `plots/step/<key>` | Scalars (+ static SeriesPoints) | per-step numbers | as the key says | sim_time, step |
| `log/collisions` | TextLog (WARN) | "t = ... s: <robot geom> hit <other geom>, depth ... mm" | - | sim_time |
| `log/steps` | TextLog (INFO) | "step <k>: <text>" | - | sim_time, step |

Executed trajectories: a growing line strip re-logged whole at every sample would cost
O(n^2) data. Instead the samples are cut into blocks of `trail_block_rows` samples (2 s at
the default rates); block `k` is its own entity, and every `trail_stride` samples (0.1 s) it
gets a row holding the strip from the last point of block `k - 1` up to that sample. A block
shows nothing before it starts and its final strip after it ends, so scrubbing `sim_time`
shows the trail up to the cursor.

Colours (RGB) are fixed: left foot blue :data:`LEFT_RGB`, right foot green
:data:`RIGHT_RGB`, a footstep that steps over an obstacle has an orange outline
:data:`STEP_OVER_RGB` (wider, and labelled "over"); obstacles as in the MuJoCo scene
:data:`OBSTACLE_RGB`; robot geoms grey :data:`ROBOT_RGB`, tinted blue/green for `left_*` and
`right_*` geoms; CoM magenta (plan) and yellow (executed); CoP plan red; collisions red
:data:`COLLISION_RGB`. In the plots a measurement is the saturated colour of its axis (x red,
y green, z blue) and its reference the pale one.

Cost: :meth:`EpisodeRecorder.log_tick` and :meth:`EpisodeRecorder.log_robot` are called at the
controller rate but only sample every `log_every_s` (on a fixed grid of sim time, so the
mean interval is exactly `log_every_s`); a skipped call is a comparison, a sample a few
copies into preallocated arrays. Every `chunk_rows` samples (and at :meth:`close`) the
buffers go to rerun with `send_columns`; that flush takes some 10-40 ms (most of it
converting the trail strips), about 6 us per controller tick on average.

Reading back: `rerun.chunk.RrdReader(path).store().stream()` yields the chunks (each with
`entity_path` (with a leading '/'), `num_rows`, `is_static`, `timeline_names`,
`to_record_batch()`, whose columns are named like `Scalars:scalars` and `sim_time`);
:func:`read_entities` sums them per entity. `rerun rrd verify|stats|print FILE` work on the
command line. The file is complete only after :meth:`EpisodeRecorder.close`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from scenes.orientation import obstacle_quat_wxyz
from sim.scene_builder import OBSTACLE_RGBA, SceneModel

APPLICATION_ID = "lola"
SIM_TIME = "sim_time"
STEP = "step"

# Sole rectangle around a foothold (the ankle's projection), in the foot's frame [m].
SOLE_BACK_M = 0.08  # heel behind the ankle
SOLE_FRONT_M = 0.18  # toe ahead of the ankle
SOLE_HALF_WIDTH_M = 0.06
FOOTSTEP_LIFT_M = 0.002  # drawn this far above the foothold so the floor does not hide it

FLOOR_SPACING_M = 0.5
FLOOR_MARGIN_M = 1.0
FORCE_SCALE_M_PER_N = 0.001

LEFT_RGB = (40, 110, 255)
RIGHT_RGB = (40, 200, 80)
STEP_OVER_RGB = (255, 150, 0)
OBSTACLE_RGB = tuple(round(255 * c) for c in OBSTACLE_RGBA[:3])
ROBOT_RGB = (175, 180, 190)
ROBOT_LEFT_RGB = (150, 175, 235)
ROBOT_RIGHT_RGB = (150, 215, 160)
FLOOR_RGB = (95, 100, 105)
COM_PLAN_RGB = (230, 60, 220)
COM_EXECUTED_RGB = (250, 215, 40)
COP_PLAN_RGB = (235, 50, 50)
LEFT_PLAN_RGB = (130, 170, 255)
RIGHT_PLAN_RGB = (130, 230, 150)
COLLISION_RGB = (255, 0, 0)
AXIS_MEAS_RGB = {"x": (220, 50, 50), "y": (40, 170, 60), "z": (50, 100, 230)}
AXIS_REF_RGB = {"x": (245, 165, 165), "y": (160, 225, 165), "z": (165, 190, 245)}

STRIP_RADIUS_M = 0.004
FOOTSTEP_RADIUS_M = 0.004
STEP_OVER_RADIUS_M = 0.008
FLOOR_RADIUS_M = 0.0015
ARROW_RADIUS_M = 0.008
COLLISION_POINT_RADIUS_M = 0.015

# Tick buffer columns: t, com(3), com_ref(3), cop(2), cop_ref(2), f_left(3), f_right(3),
# left_sole(3), right_sole(3).
_T, _COM, _COM_REF, _COP, _COP_REF = 0, slice(1, 4), slice(4, 7), slice(7, 9), slice(9, 11)
_F_LEFT, _F_RIGHT = slice(11, 14), slice(14, 17)
_LEFT_SOLE, _RIGHT_SOLE = slice(17, 20), slice(20, 23)
_TICK_COLUMNS = 23

_ROBOT_SHAPES = {
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: "ellipsoid",
}


def _xyzw(q_wxyz: np.ndarray) -> rr.Quaternion:
    w, x, y, z = (float(c) for c in q_wxyz)
    return rr.Quaternion(xyzw=[x, y, z, w])


def quat_xyzw_from_mat(mat: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotation matrices (..., 3, 3), sign w >= 0.

    Vectorised Shepperd's method: each matrix uses the largest of the four squared
    components, which keeps the division well conditioned.
    """
    m = np.asarray(mat, dtype=float).reshape(-1, 3, 3)
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    squares = np.stack(
        [
            1.0 + m00 - m11 - m22,
            1.0 - m00 + m11 - m22,
            1.0 - m00 - m11 + m22,
            1.0 + m00 + m11 + m22,
        ],
        axis=1,
    )  # (n, 4): 4 x^2, 4 y^2, 4 z^2, 4 w^2
    k = np.argmax(squares, axis=1)
    r = 0.5 * np.sqrt(np.maximum(squares[np.arange(len(m)), k], 1e-300))  # 2 |q_k|
    s = 0.25 / r
    q = np.empty((len(m), 4))
    d21, d02, d10 = m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]
    s21, s02, s10 = m[:, 2, 1] + m[:, 1, 2], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 0] + m[:, 0, 1]
    cases = (
        (r, s10 * s, s02 * s, d21 * s),  # x largest
        (s10 * s, r, s21 * s, d02 * s),  # y largest
        (s02 * s, s21 * s, r, d10 * s),  # z largest
        (d21 * s, d02 * s, d10 * s, r),  # w largest
    )
    for case, comps in enumerate(cases):
        sel = k == case
        q[sel] = np.stack(comps, axis=1)[sel]
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def sole_rectangle(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """Closed outline of a sole around a foothold (x, y, z [m], yaw [rad]). # (5, 3)"""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array(
        [
            [-SOLE_BACK_M, -SOLE_HALF_WIDTH_M],
            [SOLE_FRONT_M, -SOLE_HALF_WIDTH_M],
            [SOLE_FRONT_M, SOLE_HALF_WIDTH_M],
            [-SOLE_BACK_M, SOLE_HALF_WIDTH_M],
            [-SOLE_BACK_M, -SOLE_HALF_WIDTH_M],
        ]
    )
    out = np.empty((5, 3))
    out[:, 0] = x + c * local[:, 0] - s * local[:, 1]
    out[:, 1] = y + s * local[:, 0] + c * local[:, 1]
    out[:, 2] = z + FOOTSTEP_LIFT_M
    return out


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals of a triangle mesh. # (n, 3)"""
    tri = vertices[faces]  # (m, 3, 3)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # (m, 3), |.| = 2 area
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(norm > 0.0, norm, 1.0)


def _grid_lines(x0: float, x1: float, y0: float, y1: float, spacing: float) -> list[np.ndarray]:
    xs = np.arange(math.floor(x0 / spacing), math.ceil(x1 / spacing) + 1) * spacing
    ys = np.arange(math.floor(y0 / spacing), math.ceil(y1 / spacing) + 1) * spacing
    lines = [np.array([[x, ys[0], 0.0], [x, ys[-1], 0.0]]) for x in xs]
    lines += [np.array([[xs[0], y, 0.0], [xs[-1], y, 0.0]]) for y in ys]
    return lines


class _Decimator:
    """Says yes once per cell of a fixed grid of sim time (cells `every_s` wide)."""

    __slots__ = ("every_s", "next_s")

    def __init__(self, every_s: float) -> None:
        self.every_s = every_s
        self.next_s = -math.inf

    def due(self, t_s: float) -> bool:
        if t_s < self.next_s:
            return False
        self.next_s = (math.floor(t_s / self.every_s + 1e-9) + 1.0) * self.every_s - 1e-9
        return True


class EpisodeRecorder:
    """Writes one episode to a rerun `.rrd` file in the layout of the module docstring.

    Args:
        path: The `.rrd` file to write (its folder is created).
        scene_model: The compiled scene (obstacles, robot collision geoms, names).
        log_every_s: Sampling interval in [s] of the per-tick data (robot poses, executed
            trajectories, plots, force arrows), and the shortest interval between two logged
            collisions of the same pair of geoms.
        recording_id: Rerun's recording id; None for a random one.
        chunk_rows: Samples buffered before they are sent with `send_columns`.
        trail_block_rows: Samples per block (entity) of the executed trajectories.
        trail_stride: An executed trajectory gets a new row every this many samples
            (its strips still hold every sample).
        force_scale_m_per_n: Length in [m] of a force arrow per [N] of force.
        max_collision_points: How many of the latest collision points `world/collisions`
            shows.
    """

    def __init__(
        self,
        path: Path,
        scene_model: SceneModel,
        *,
        log_every_s: float = 0.02,
        recording_id: str | None = None,
        chunk_rows: int = 500,
        trail_block_rows: int = 100,
        trail_stride: int = 5,
        force_scale_m_per_n: float = FORCE_SCALE_M_PER_N,
        max_collision_points: int = 1000,
    ) -> None:
        if not (math.isfinite(log_every_s) and log_every_s > 0.0):
            raise ValueError(f"log_every_s must be a finite time > 0 s, got {log_every_s!r}")
        for name, value in (
            ("chunk_rows", chunk_rows),
            ("trail_block_rows", trail_block_rows),
            ("trail_stride", trail_stride),
        ):
            if value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.scene_model = scene_model
        self.log_every_s = float(log_every_s)
        self.chunk_rows = int(chunk_rows)
        self.trail_block_rows = int(trail_block_rows)
        self.trail_stride = int(trail_stride)
        self.force_scale_m_per_n = float(force_scale_m_per_n)
        self.max_collision_points = int(max_collision_points)

        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)
        self.rec.set_log_tick_enabled(False)
        self.rec.save(self.path)
        self._closed = False

        model = scene_model.model
        self._robot_ids = np.asarray(scene_model.robot_geom_ids, dtype=int)
        self._robot_names = [scene_model.geom_name(int(g)) for g in self._robot_ids]
        for g, name in zip(self._robot_ids, self._robot_names, strict=True):
            if int(model.geom_type[g]) not in _ROBOT_SHAPES:
                kind = mujoco.mjtGeom(int(model.geom_type[g])).name
                raise ValueError(
                    f"robot geom '{name}' is a {kind}; the recorder draws "
                    f"{sorted(_ROBOT_SHAPES.values())}"
                )
        n_geoms = len(self._robot_ids)
        self._robot_shapes_logged = False
        self._robot_due = _Decimator(self.log_every_s)
        self._robot_n = 0
        self._robot_t = np.empty(self.chunk_rows)
        self._robot_pos = np.empty((self.chunk_rows, n_geoms, 3))
        self._robot_mat = np.empty((self.chunk_rows, n_geoms, 9))
        # moving obstacles: their shapes stay static at the start pose and the entity gets
        # the translation v t at the robot's sample times (the motion is exact: pos + v t)
        self._moving = [
            (o.name, np.array([*o.velocity, 0.0])) for o in scene_model.scene.obstacles if o.moving
        ]

        self._tick_due = _Decimator(self.log_every_s)
        self._distance_due = _Decimator(self.log_every_s)
        self._tick_n = 0
        self._tick = np.empty((self.chunk_rows, _TICK_COLUMNS))
        self._tick_total = 0  # samples sent so far
        self._trail: dict[str, list[np.ndarray]] = {}

        self._collision_due: dict[tuple[str, str], _Decimator] = {}
        self._collision_points: list[np.ndarray] = []
        self._collision_labels: list[str] = []
        self._step_keys: set[str] = set()

        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._declare_series()

    # ----------------------------------------------------------------------------------
    # Context manager.

    def __enter__(self) -> EpisodeRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------------------------
    # Static scene.

    def log_static(self) -> None:
        """Log the floor grid, the obstacles and the robot's geom shapes (all static)."""
        self._check_open()
        scene = self.scene_model.scene
        for obstacle in scene.obstacles:
            self.rec.log(f"world/obstacles/{obstacle.name}", self._obstacle(obstacle), static=True)
        xs = [scene.start.x, scene.goal.x]
        ys = [scene.start.y, scene.goal.y]
        for obstacle in scene.obstacles:
            if obstacle.shape == "mesh":
                v = obstacle.vertices_world()
                xs += [float(v[:, 0].min()), float(v[:, 0].max())]
                ys += [float(v[:, 1].min()), float(v[:, 1].max())]
            else:
                xs.append(obstacle.pos[0])
                ys.append(obstacle.pos[1])
        lines = _grid_lines(
            min(xs) - FLOOR_MARGIN_M,
            max(xs) + FLOOR_MARGIN_M,
            min(ys) - FLOOR_MARGIN_M,
            max(ys) + FLOOR_MARGIN_M,
            FLOOR_SPACING_M,
        )
        self.rec.log(
            "world/floor",
            rr.LineStrips3D(lines, colors=FLOOR_RGB, radii=FLOOR_RADIUS_M),
            static=True,
        )
        self._log_robot_shapes()

    @staticmethod
    def _obstacle(obstacle: Any) -> rr.AsComponents:
        color = OBSTACLE_RGB
        label = obstacle.name
        if obstacle.shape == "box":
            return rr.Boxes3D(
                centers=[obstacle.pos],
                sizes=[obstacle.size],
                quaternions=[_xyzw(obstacle_quat_wxyz(obstacle))],
                colors=color,
                fill_mode="solid",
                labels=label,
            )
        if obstacle.shape == "sphere":
            r = obstacle.radius
            return rr.Ellipsoids3D(
                centers=[obstacle.pos],
                half_sizes=[[r, r, r]],
                colors=color,
                fill_mode="solid",
                labels=label,
            )
        if obstacle.shape == "cylinder":
            return rr.Cylinders3D(
                centers=[obstacle.pos],
                lengths=[obstacle.length],
                radii=[obstacle.radius],
                quaternions=[_xyzw(obstacle_quat_wxyz(obstacle))],
                colors=color,
                fill_mode="solid",
                labels=label,
            )
        if obstacle.shape == "capsule":
            # rerun's capsule runs from its origin along +z; MuJoCo's is centred.
            start = np.asarray(obstacle.pos) - 0.5 * obstacle.length * obstacle.axis_world()
            return rr.Capsules3D(
                translations=[start],
                lengths=[obstacle.length],
                radii=[obstacle.radius],
                quaternions=[_xyzw(obstacle_quat_wxyz(obstacle))],
                colors=color,
                fill_mode="solid",
                labels=label,
            )
        if obstacle.shape == "mesh":
            vertices = obstacle.vertices_world()
            faces = np.asarray(obstacle.faces())
            return rr.Mesh3D(
                vertex_positions=vertices,
                triangle_indices=faces,
                vertex_normals=vertex_normals(vertices, faces),
                albedo_factor=color,
            )
        raise ValueError(
            f"obstacle '{obstacle.name}' has shape {obstacle.shape!r}; the recorder draws "
            "box, sphere, cylinder, capsule, mesh"
        )

    def _log_robot_shapes(self) -> None:
        if self._robot_shapes_logged:
            return
        model = self.scene_model.model
        for g, name in zip(self._robot_ids, self._robot_names, strict=True):
            size = model.geom_size[g]
            shape = _ROBOT_SHAPES[int(model.geom_type[g])]
            color = ROBOT_RGB
            if name.startswith("left_"):
                color = ROBOT_LEFT_RGB
            elif name.startswith("right_"):
                color = ROBOT_RIGHT_RGB
            if shape == "capsule":
                archetype = rr.Capsules3D(
                    translations=[[0.0, 0.0, -size[1]]],
                    lengths=[2.0 * size[1]],
                    radii=[size[0]],
                    colors=color,
                    fill_mode="solid",
                )
            elif shape == "sphere":
                archetype = rr.Ellipsoids3D(
                    half_sizes=[[size[0]] * 3], colors=color, fill_mode="solid"
                )
            elif shape == "ellipsoid":
                archetype = rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode="solid")
            elif shape == "cylinder":
                archetype = rr.Cylinders3D(
                    lengths=[2.0 * size[1]], radii=[size[0]], colors=color, fill_mode="solid"
                )
            else:  # box
                archetype = rr.Boxes3D(half_sizes=[size], colors=color, fill_mode="solid")
            self.rec.log(f"world/robot/{name}", archetype, static=True)
        self._robot_shapes_logged = True

    def _declare_series(self) -> None:
        for axis in "xyz":
            self._series(f"plots/com/{axis}_ref", AXIS_REF_RGB[axis], f"CoM {axis} ref [m]")
            self._series(f"plots/com/{axis}_meas", AXIS_MEAS_RGB[axis], f"CoM {axis} [m]")
        for axis in "xy":
            self._series(f"plots/cop/{axis}_ref", AXIS_REF_RGB[axis], f"CoP {axis} ref [m]")
            self._series(f"plots/cop/{axis}_meas", AXIS_MEAS_RGB[axis], f"CoP {axis} [m]")
        self._series("plots/force/left_z", LEFT_RGB, "left f_z [N]")
        self._series("plots/force/right_z", RIGHT_RGB, "right f_z [N]")

    def _series(self, entity: str, color: tuple[int, int, int], name: str) -> None:
        self.rec.log(entity, rr.SeriesLines(colors=color, names=name, widths=1.5), static=True)

    # ----------------------------------------------------------------------------------
    # Per-tick data (buffered).

    def log_robot(self, t_s: float, data: mujoco.MjData) -> None:
        """Sample the poses of the robot's collision geoms (every `log_every_s` of sim time).

        Args:
            t_s: Simulation time in [s].
            data: MuJoCo data after `mj_forward`/`mj_step` (reads geom_xpos, geom_xmat).
        """
        if not self._robot_due.due(t_s):
            return
        self._check_open()
        i = self._robot_n
        self._robot_t[i] = t_s
        self._robot_pos[i] = data.geom_xpos[self._robot_ids]
        self._robot_mat[i] = data.geom_xmat[self._robot_ids]
        self._robot_n = i + 1
        if self._robot_n == self.chunk_rows:
            self._flush_robot()

    def log_tick(
        self,
        t_s: float,
        *,
        com: Sequence[float],
        com_ref: Sequence[float],
        cop: Sequence[float],
        cop_ref: Sequence[float],
        left_force: float | Sequence[float],
        right_force: float | Sequence[float],
        left_sole: Sequence[float],
        right_sole: Sequence[float],
    ) -> None:
        """Sample one controller tick (every `log_every_s` of sim time).

        Args:
            t_s: Simulation time in [s].
            com, com_ref: Measured and reference centre of mass (3,) in [m], world.
            cop, cop_ref: Measured and reference centre of pressure (2,) or (3,) in [m];
                only x and y are kept.
            left_force, right_force: Contact force on each sole in [N], world: a vector (3,)
                or its vertical component alone.
            left_sole, right_sole: Sole positions (3,) in [m], world (the `*_sole` sites):
                the executed foot trajectories and where the force arrows start.
        """
        if not self._tick_due.due(t_s):
            return
        self._check_open()
        row = self._tick[self._tick_n]
        row[_T] = t_s
        row[_COM] = com
        row[_COM_REF] = com_ref
        row[_COP] = cop[:2]
        row[_COP_REF] = cop_ref[:2]
        if np.ndim(left_force) == 0:
            row[_F_LEFT] = (0.0, 0.0, left_force)
        else:
            row[_F_LEFT] = left_force
        if np.ndim(right_force) == 0:
            row[_F_RIGHT] = (0.0, 0.0, right_force)
        else:
            row[_F_RIGHT] = right_force
        row[_LEFT_SOLE] = left_sole
        row[_RIGHT_SOLE] = right_sole
        self._tick_n += 1
        if self._tick_n == self.chunk_rows:
            self._flush_ticks()

    def _flush_robot(self) -> None:
        n = self._robot_n
        if n == 0:
            return
        self._log_robot_shapes()
        times = [rr.TimeColumn(SIM_TIME, duration=self._robot_t[:n].copy())]
        for k, name in enumerate(self._robot_names):
            self.rec.send_columns(
                f"world/robot/{name}",
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=self._robot_pos[:n, k],
                    # quaternions: rerun converts mat3x3 element by element, 10x slower
                    quaternion=quat_xyzw_from_mat(self._robot_mat[:n, k]),
                ),
            )
        for name, velocity in self._moving:
            self.rec.send_columns(
                f"world/obstacles/{name}",
                indexes=times,
                columns=rr.Transform3D.columns(translation=self._robot_t[:n, None] * velocity),
            )
        self._robot_n = 0

    def _flush_ticks(self, *, final: bool = False) -> None:
        n = self._tick_n
        if n == 0:
            return
        buf = self._tick[:n]
        times = [rr.TimeColumn(SIM_TIME, duration=buf[:, _T].copy())]

        def scalars(entity: str, values: np.ndarray) -> None:
            self.rec.send_columns(
                entity, indexes=times, columns=rr.Scalars.columns(scalars=values.copy())
            )

        for a, axis in enumerate("xyz"):
            scalars(f"plots/com/{axis}_ref", buf[:, _COM_REF][:, a])
            scalars(f"plots/com/{axis}_meas", buf[:, _COM][:, a])
        for a, axis in enumerate("xy"):
            scalars(f"plots/cop/{axis}_ref", buf[:, _COP_REF][:, a])
            scalars(f"plots/cop/{axis}_meas", buf[:, _COP][:, a])
        scalars("plots/force/left_z", buf[:, _F_LEFT][:, 2])
        scalars("plots/force/right_z", buf[:, _F_RIGHT][:, 2])

        for side, force, sole, color in (
            ("left", _F_LEFT, _LEFT_SOLE, LEFT_RGB),
            ("right", _F_RIGHT, _RIGHT_SOLE, RIGHT_RGB),
        ):
            self.rec.send_columns(
                f"world/forces/{side}",
                indexes=times,
                columns=rr.Arrows3D.columns(
                    vectors=buf[:, force] * self.force_scale_m_per_n,
                    origins=buf[:, sole].copy(),
                    colors=np.tile(color, (n, 1)),
                    radii=np.full(n, ARROW_RADIUS_M),
                ),
            )

        for what, cols, color in (
            ("com", _COM, COM_EXECUTED_RGB),
            ("left_foot", _LEFT_SOLE, LEFT_RGB),
            ("right_foot", _RIGHT_SOLE, RIGHT_RGB),
        ):
            self._send_trail(what, buf[:, _T], buf[:, cols], color, final=final)
        self._tick_total += n
        self._tick_n = 0

    def _send_trail(
        self, what: str, t: np.ndarray, points: np.ndarray, color: tuple, *, final: bool
    ) -> None:
        """Executed trajectory samples `points` (n, 3) at times `t` as per-block trails.

        A row every `trail_stride` samples, at the end of each block and, when `final`,
        at the last sample.
        """
        block_rows, stride = self.trail_block_rows, self.trail_stride
        trail = self._trail.setdefault(what, [])  # points of the current block (+ prefix)
        rows: dict[int, tuple[list[float], list[np.ndarray]]] = {}
        last = len(points) - 1 if final else -1
        for j, p in enumerate(points):
            g = self._tick_total + j  # sample index in the episode
            trail.append(p.copy())
            in_block = g % block_rows
            if (in_block + 1) % stride == 0 or in_block == block_rows - 1 or j == last:
                times, strips = rows.setdefault(g // block_rows, ([], []))
                times.append(float(t[j]))
                strips.append(np.array(trail))
            if in_block == block_rows - 1:
                del trail[:-1]  # the next block starts where this one ends
        for block, (times, strips) in rows.items():
            n = len(strips)
            self.rec.send_columns(
                f"world/executed/{what}/{block:04d}",
                indexes=[rr.TimeColumn(SIM_TIME, duration=times)],
                columns=rr.LineStrips3D.columns(
                    strips=strips,
                    colors=np.tile(color, (n, 1)),
                    radii=np.full(n, STRIP_RADIUS_M),
                ),
            )

    # ----------------------------------------------------------------------------------
    # Events (logged at once).

    def log_footsteps(
        self, t_s: float, footholds: Iterable[Any], *, step_over: Sequence[bool] | None = None
    ) -> None:
        """Log the footholds' sole rectangles; replaces the footholds logged before.

        Args:
            t_s: Simulation time in [s] from which these footholds hold.
            footholds: Objects with `foot` ("left" | "right"), `x`, `y`, `z` [m] and `yaw`
                [rad] of the ankle's projection on the sole.
            step_over: One flag per foothold, true where the step swings over an obstacle;
                None reads a `step_over` attribute of each foothold (absent: false).
        """
        self._check_open()
        footholds = list(footholds)
        if step_over is None:
            flags = [bool(getattr(f, "step_over", False)) for f in footholds]
        else:
            flags = [bool(s) for s in step_over]
            if len(flags) != len(footholds):
                raise ValueError(
                    f"step_over has {len(flags)} flags for {len(footholds)} footholds; "
                    "give one flag per foothold"
                )
        strips, colors, radii, labels = [], [], [], []
        for i, (f, over) in enumerate(zip(footholds, flags, strict=True)):
            if f.foot not in ("left", "right"):
                raise ValueError(f"foothold {i} has foot {f.foot!r}; valid feet: left, right")
            strips.append(sole_rectangle(f.x, f.y, f.z, f.yaw))
            if over:
                colors.append(STEP_OVER_RGB)
                radii.append(STEP_OVER_RADIUS_M)
            else:
                colors.append(LEFT_RGB if f.foot == "left" else RIGHT_RGB)
                radii.append(FOOTSTEP_RADIUS_M)
            labels.append(f"{i} {f.foot[0].upper()}" + (" over" if over else ""))
        self._at(t_s)
        self.rec.log(
            "world/footsteps",
            rr.LineStrips3D(strips, colors=colors, radii=radii, labels=labels, show_labels=False)
            if strips
            else rr.LineStrips3D.cleared(),
        )

    def log_plan(
        self,
        t_s: float,
        step_index: int,
        times_s: Sequence[float],
        com_ref: np.ndarray,
        left_foot_ref: np.ndarray,
        right_foot_ref: np.ndarray,
        cop_ref: np.ndarray,
    ) -> None:
        """Log the planned trajectories of one step as line strips (replacing the last plan).

        Args:
            t_s: Simulation time in [s] at which the plan was made.
            step_index: Index of the step.
            times_s: Sample times of the plan in [s]. # (n,)
            com_ref, left_foot_ref, right_foot_ref: Planned positions in [m], world. # (n, 3)
            cop_ref: Planned CoP in [m], world; (n, 2) is drawn on the floor. # (n, 2|3)
        """
        self._check_open()
        n = len(times_s)
        arrays = {}
        for name, value, widths in (
            ("com_ref", com_ref, (3,)),
            ("left_foot_ref", left_foot_ref, (3,)),
            ("right_foot_ref", right_foot_ref, (3,)),
            ("cop_ref", cop_ref, (2, 3)),
        ):
            a = np.asarray(value, dtype=float)
            if a.ndim != 2 or a.shape[0] != n or a.shape[1] not in widths:
                want = " or ".join(f"({n}, {w})" for w in widths)
                raise ValueError(
                    f"{name} has shape {a.shape}; expected {want} for {n} sample times"
                )
            if a.shape[1] == 2:
                a = np.column_stack([a, np.zeros(n)])
            arrays[name] = a
        self._at(t_s, step_index)
        for entity, key, color in (
            ("world/plan/com", "com_ref", COM_PLAN_RGB),
            ("world/plan/left_foot", "left_foot_ref", LEFT_PLAN_RGB),
            ("world/plan/right_foot", "right_foot_ref", RIGHT_PLAN_RGB),
            ("world/plan/cop", "cop_ref", COP_PLAN_RGB),
        ):
            self.rec.log(
                entity,
                rr.LineStrips3D([arrays[key]], colors=color, radii=STRIP_RADIUS_M),
            )

    def log_distances(
        self,
        t_s: float,
        names: Sequence[tuple[str, str]],
        p1: np.ndarray,
        p2: np.ndarray,
        distance_m: np.ndarray,
        activation_m: float,
    ) -> None:
        """The closest pairs (inside the activation distance) at one tick, decimated.

        `world/distances`: a line between each pair's witness points, red at contact fading
        to green at the activation distance; `plots/distance/{left,right}_min` the smallest
        distance of each leg's pairs [m] (NaN when none is active); `plots/distance/
        active_pairs` how many pairs are active.
        """
        self._check_open()
        if not self._distance_due.due(t_s):
            return
        self._at(t_s)
        d = np.asarray(distance_m, dtype=float)
        k = d.size
        if k:
            u = np.clip(d / max(activation_m, 1e-9), 0.0, 1.0)[:, None]
            colors = ((1.0 - u) * np.array([230, 40, 40]) + u * np.array([40, 200, 80])).astype(
                np.uint8
            )
            strips = np.stack([np.asarray(p1, float), np.asarray(p2, float)], axis=1)
            labels = [f"{a}-{b} {1000 * v:.0f} mm" for (a, b), v in zip(names, d, strict=True)]
            self.rec.log(
                "world/distances",
                rr.LineStrips3D(strips, colors=colors, radii=0.003, labels=labels),
            )
        else:
            self.rec.log("world/distances", rr.Clear(recursive=False))
        for side in ("left", "right"):
            vals = [v for (a, _), v in zip(names, d, strict=True) if a.startswith(side + "_")]
            self.rec.log(
                f"plots/distance/{side}_min", rr.Scalars(min(vals) if vals else float("nan"))
            )
        self.rec.log("plots/distance/active_pairs", rr.Scalars(float(k)))

    def log_prediction(
        self,
        t_s: float,
        step_index: int,
        times_s: Sequence[float],
        com: np.ndarray,
        soles: np.ndarray,
        min_distance_m: np.ndarray,
        cost_history: Sequence[float],
    ) -> None:
        """The optimiser's prediction of the chosen set of one step, and its cost history.

        `world/predicted/{com,left_foot,right_foot}`: predicted trajectories (beside
        `world/executed/...`); `plots/predicted/min_distance` the predicted closest obstacle
        distance over the step's times [m]; `plots/cost/step_<k>` the cost over the
        optimiser's iterations on the `iteration` timeline.
        """
        self._check_open()
        com = np.asarray(com, float)
        soles = np.asarray(soles, float)
        self._at(t_s, step_index)
        self.rec.log(
            "world/predicted/com",
            rr.LineStrips3D([com], colors=(200, 120, 255), radii=STRIP_RADIUS_M),
        )
        for k, side in enumerate(("left", "right")):
            self.rec.log(
                f"world/predicted/{side}_foot",
                rr.LineStrips3D([soles[:, k]], colors=(255, 170, 60), radii=STRIP_RADIUS_M),
            )
        times = np.asarray(times_s, float)[: len(min_distance_m)]
        d = np.asarray(min_distance_m, float)
        d = np.where(np.isfinite(d), d, np.nan)
        self.rec.send_columns(
            "plots/predicted/min_distance",
            indexes=[rr.TimeColumn(SIM_TIME, duration=times)],
            columns=rr.Scalars.columns(scalars=d),
        )
        hist = np.asarray(cost_history, float)
        if hist.size:
            self.rec.send_columns(
                f"plots/cost/step_{step_index:03d}",
                indexes=[rr.TimeColumn("iteration", sequence=np.arange(hist.size))],
                columns=rr.Scalars.columns(scalars=hist),
            )

    def log_collision(
        self, t_s: float, robot_geom: str, other_geom: str, depth_m: float, point: Sequence[float]
    ) -> None:
        """Log a contact between a robot geom and another geom (an obstacle, the robot).

        The same pair is logged at most once per `log_every_s`, so a caller may report a
        lasting contact at every tick.

        Args:
            t_s: Simulation time in [s].
            robot_geom, other_geom: Geom names as `SceneModel.geom_name` gives them.
            depth_m: Penetration depth in [m] (>= 0).
            point: Contact point (3,) in [m], world.
        """
        self._check_open()
        pair = (robot_geom, other_geom)
        due = self._collision_due.get(pair)
        if due is None:
            due = self._collision_due[pair] = _Decimator(self.log_every_s)
        if not due.due(t_s):
            return
        self._collision_points.append(np.asarray(point, dtype=float).reshape(3))
        self._collision_labels.append(f"{robot_geom} / {other_geom}")
        keep = self.max_collision_points
        self._collision_points = self._collision_points[-keep:]
        self._collision_labels = self._collision_labels[-keep:]
        self._at(t_s)
        self.rec.log(
            "world/collisions",
            rr.Points3D(
                np.array(self._collision_points),
                colors=COLLISION_RGB,
                radii=COLLISION_POINT_RADIUS_M,
                labels=self._collision_labels,
                show_labels=False,
            ),
        )
        self.rec.log(
            "log/collisions",
            rr.TextLog(
                f"t = {t_s:.3f} s: {robot_geom} hit {other_geom}, depth {1e3 * depth_m:.1f} mm",
                level=rr.TextLogLevel.WARN,
            ),
        )

    def log_step(
        self, step_index: int, t_s: float, text: str, scalars: Mapping[str, float]
    ) -> None:
        """Log per-step information on both timelines.

        Args:
            step_index: Index of the step (the `step` timeline).
            t_s: Simulation time in [s] (the `sim_time` timeline), e.g. the step's start.
            text: One line for the `log/steps` text log.
            scalars: Numbers of the step, each plotted at `plots/step/<key>`; put the unit
                in the key (`step_time_s`, `length_m`).
        """
        self._check_open()
        self._at(t_s, step_index)
        for key, value in scalars.items():
            entity = f"plots/step/{rr.escape_entity_path_part(key)}"
            if key not in self._step_keys:
                self.rec.log(entity, rr.SeriesPoints(names=key), static=True)
                self._step_keys.add(key)
            self.rec.log(entity, rr.Scalars(float(value)))
        self.rec.log("log/steps", rr.TextLog(f"step {step_index}: {text}"))

    def _at(self, t_s: float, step_index: int | None = None) -> None:
        self.rec.reset_time()
        self.rec.set_time(SIM_TIME, duration=float(t_s))
        if step_index is not None:
            self.rec.set_time(STEP, sequence=int(step_index))

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"the recording {self.path} is closed; make a new EpisodeRecorder")

    # ----------------------------------------------------------------------------------

    def close(self) -> Path:
        """Send the buffered samples and close the file, which is then complete.

        Calling it again does nothing. Returns the path of the `.rrd` file.
        """
        if self._closed:
            return self.path
        self._flush_robot()
        self._flush_ticks(final=True)
        self.rec.flush()
        self.rec.disconnect()
        self._closed = True
        return self.path


@dataclass
class EntityRows:
    """What an `.rrd` file holds for one entity path (summed over its chunks)."""

    rows: int = 0
    static: bool = False
    timelines: set[str] = field(default_factory=set)
    components: set[str] = field(default_factory=set)


def read_entities(path: Path) -> dict[str, EntityRows]:
    """Entity paths of a recording (without the leading '/') and what each holds.

    Reads the first recording store of the file with `rerun.chunk.RrdReader`.
    """
    store = rr.chunk.RrdReader(Path(path)).store()
    out: dict[str, EntityRows] = {}
    for chunk in store.stream():
        entry = out.setdefault(chunk.entity_path.lstrip("/"), EntityRows())
        entry.rows += chunk.num_rows
        entry.static |= chunk.is_static
        entry.timelines |= set(chunk.timeline_names)
        names = chunk.to_record_batch().schema.names
        entry.components |= {n for n in names if ":" in n}
    return out
