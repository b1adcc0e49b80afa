"""The recording's per-tick data: sampled on a fixed grid of sim time, buffered, sent in
columns.

`PoseSamples` holds the poses of the robot's collision geoms (`world/robot/<geom>`) and the
translations of the moving obstacles; `TickSamples` the CoM, CoP and force plots, the force
arrows and the executed trajectories (`world/executed/...`, growing block by block; see
`sim.recording`). Both write a sample into preallocated arrays (a few copies) and send
every `chunk_rows` samples with `send_columns`. Whether a tick is sampled at all is a
`Decimator`'s question, asked by the caller before any other work.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import rerun as rr

from sim.recording_scene import log_robot_shapes
from sim.recording_style import (
    ARROW_RADIUS_M,
    AXIS_MEAS_RGB,
    AXIS_REF_RGB,
    COM_EXECUTED_RGB,
    LEFT_RGB,
    RIGHT_RGB,
    SIM_TIME,
    STRIP_RADIUS_M,
)
from sim.scene_builder import SceneModel

# Tick buffer columns: t, com(3), com_ref(3), cop(2), cop_ref(2), f_left(3), f_right(3),
# left_sole(3), right_sole(3).
_T, _COM, _COM_REF, _COP, _COP_REF = 0, slice(1, 4), slice(4, 7), slice(7, 9), slice(9, 11)
_F_LEFT, _F_RIGHT = slice(11, 14), slice(14, 17)
_LEFT_SOLE, _RIGHT_SOLE = slice(17, 20), slice(20, 23)
_TICK_COLUMNS = 23


class Decimator:
    """Says yes once per cell of a fixed grid of sim time (cells `every_s` wide [s])."""

    __slots__ = ("every_s", "next_s")

    def __init__(self, every_s: float) -> None:
        self.every_s = every_s
        self.next_s = -math.inf

    def due(self, t_s: float) -> bool:
        """Whether sim time `t_s` [s] is the first call in its cell."""
        if t_s < self.next_s:
            return False
        self.next_s = (math.floor(t_s / self.every_s + 1e-9) + 1.0) * self.every_s - 1e-9
        return True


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


class PoseSamples:
    """Sampled poses of the robot's collision geoms and translations of moving obstacles.

    The geoms' static shapes are logged once (`log_shapes`, at the latest before the first
    poses are sent); a moving obstacle keeps its static shape at the start pose and gets
    the translation v t at the robot's sample times (the motion is exact: pos + v t).
    """

    def __init__(self, rec: rr.RecordingStream, scene_model: SceneModel, chunk_rows: int):
        self.rec = rec
        self.model = scene_model.model
        self.geom_ids = np.asarray(scene_model.robot_geom_ids, dtype=int)
        self.names = [scene_model.geom_name(int(g)) for g in self.geom_ids]
        self.moving = [
            (o.name, np.array([*o.velocity, 0.0])) for o in scene_model.scene.obstacles if o.moving
        ]
        self.chunk_rows = chunk_rows
        self.shapes_logged = False
        self.n = 0
        self.t = np.empty(chunk_rows)
        self.pos = np.empty((chunk_rows, len(self.geom_ids), 3))
        self.mat = np.empty((chunk_rows, len(self.geom_ids), 9))

    def log_shapes(self) -> None:
        """Log the geoms' static shapes (once)."""
        if not self.shapes_logged:
            log_robot_shapes(self.rec, self.model, self.geom_ids, self.names)
            self.shapes_logged = True

    def add(self, t_s: float, data: mujoco.MjData) -> None:
        """One sample at sim time `t_s` [s] from `data.geom_xpos`/`geom_xmat`."""
        i = self.n
        self.t[i] = t_s
        self.pos[i] = data.geom_xpos[self.geom_ids]
        self.mat[i] = data.geom_xmat[self.geom_ids]
        self.n = i + 1
        if self.n == self.chunk_rows:
            self.flush()

    def flush(self) -> None:
        """Send the buffered samples."""
        n = self.n
        if n == 0:
            return
        self.log_shapes()
        times = [rr.TimeColumn(SIM_TIME, duration=self.t[:n].copy())]
        for k, name in enumerate(self.names):
            self.rec.send_columns(
                f"world/robot/{name}",
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=self.pos[:n, k],
                    # quaternions: rerun converts mat3x3 element by element, 10x slower
                    quaternion=quat_xyzw_from_mat(self.mat[:n, k]),
                ),
            )
        for name, velocity in self.moving:
            self.rec.send_columns(
                f"world/obstacles/{name}",
                indexes=times,
                columns=rr.Transform3D.columns(translation=self.t[:n, None] * velocity),
            )
        self.n = 0


def declare_tick_series(rec: rr.RecordingStream) -> None:
    """The static styles (colour, name) of the CoM, CoP and force plots."""

    def series(entity: str, color: tuple[int, int, int], name: str) -> None:
        rec.log(entity, rr.SeriesLines(colors=color, names=name, widths=1.5), static=True)

    for axis in "xyz":
        series(f"plots/com/{axis}_ref", AXIS_REF_RGB[axis], f"CoM {axis} ref [m]")
        series(f"plots/com/{axis}_meas", AXIS_MEAS_RGB[axis], f"CoM {axis} [m]")
    for axis in "xy":
        series(f"plots/cop/{axis}_ref", AXIS_REF_RGB[axis], f"CoP {axis} ref [m]")
        series(f"plots/cop/{axis}_meas", AXIS_MEAS_RGB[axis], f"CoP {axis} [m]")
    series("plots/force/left_z", LEFT_RGB, "left f_z [N]")
    series("plots/force/right_z", RIGHT_RGB, "right f_z [N]")


class TickSamples:
    """Sampled CoM, CoP, contact forces and sole positions: the plots, the force arrows and
    the executed trajectories.

    Args:
        rec: The recording stream.
        chunk_rows: Samples buffered before they are sent.
        trail_block_rows: Samples per block (entity) of the executed trajectories.
        trail_stride: An executed trajectory gets a new row every this many samples.
        force_scale_m_per_n: Length [m] of a force arrow per [N].
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        chunk_rows: int,
        trail_block_rows: int,
        trail_stride: int,
        force_scale_m_per_n: float,
    ):
        self.rec = rec
        self.chunk_rows = chunk_rows
        self.trail_block_rows = trail_block_rows
        self.trail_stride = trail_stride
        self.force_scale_m_per_n = force_scale_m_per_n
        self.n = 0
        self.buffer = np.empty((chunk_rows, _TICK_COLUMNS))
        self.total = 0  # samples sent so far
        self.trail: dict[str, list[np.ndarray]] = {}

    def add(self, t_s, com, com_ref, cop, cop_ref, left_force, right_force, left_sole, right_sole):
        """One sample (units and frames as `EpisodeRecorder.log_tick` documents them)."""
        row = self.buffer[self.n]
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
        self.n += 1
        if self.n == self.chunk_rows:
            self.flush()

    def flush(self, *, final: bool = False) -> None:
        """Send the buffered samples (`final`: the last ones, which end every trail)."""
        n = self.n
        if n == 0:
            return
        buf = self.buffer[:n]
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
            self.send_trail(what, buf[:, _T], buf[:, cols], color, final=final)
        self.total += n
        self.n = 0

    def send_trail(
        self, what: str, t: np.ndarray, points: np.ndarray, color: tuple, *, final: bool
    ) -> None:
        """Executed trajectory samples `points` (n, 3) at times `t` as per-block trails.

        A row every `trail_stride` samples, at the end of each block and, when `final`,
        at the last sample.
        """
        block_rows, stride = self.trail_block_rows, self.trail_stride
        trail = self.trail.setdefault(what, [])  # points of the current block (+ prefix)
        rows: dict[int, tuple[list[float], list[np.ndarray]]] = {}
        last = len(points) - 1 if final else -1
        for j, p in enumerate(points):
            g = self.total + j  # sample index in the episode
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
