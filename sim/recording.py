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
| `world/footsteps` | LineStrips3D | sole outlines of the footholds (`robot.model.SOLE_BACK_M` behind to `SOLE_FRONT_M` ahead along the foot, +-`SOLE_HALF_WIDTH_M` across: -0.08 to +0.18 m, +-0.06 m); left blue, right green, a step-over (`Foothold.step_over`) orange and wider | m | sim_time |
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

Colours (RGB, in `sim.recording_style`) are fixed: left foot blue :data:`LEFT_RGB`, right foot green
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

Reading back: :func:`read_entities` and :func:`read_rows` (`sim.recording_readback`, on
`rerun.chunk.RrdReader`); `rerun rrd verify|stats|print FILE` work on the command line. The
file is complete only after :meth:`EpisodeRecorder.close`.

The parts, one concern each: this module (the layout, the recorder's interface),
`sim.recording_style` (timelines, colours, widths), `sim.recording_scene` (the static scene
shapes), `sim.recording_ticks` (per-tick sampling and buffers), `sim.recording_steps`
(per-step data and events, logged at once), `sim.recording_readback` (reading a file back).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from sim.recording_readback import EntityRows, read_entities, read_rows
from sim.recording_scene import check_robot_geoms, log_static_scene
from sim.recording_steps import (
    CollisionLog,
    DistanceScalars,
    footsteps_archetype,
    log_distances,
    log_plan,
    log_prediction,
    sole_rectangle,
)
from sim.recording_style import APPLICATION_ID, FORCE_SCALE_M_PER_N, SIM_TIME, STEP
from sim.recording_ticks import (
    Decimator,
    PoseSamples,
    TickSamples,
    declare_tick_series,
    quat_xyzw_from_mat,
)
from sim.scene_builder import SceneModel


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
        _check_sampling(log_every_s, chunk_rows, trail_block_rows, trail_stride)
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.scene_model = scene_model
        self.log_every_s = float(log_every_s)
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)
        self.rec.set_log_tick_enabled(False)
        self.rec.save(self.path)
        self._closed = False
        self._poses = PoseSamples(self.rec, scene_model, int(chunk_rows))
        check_robot_geoms(scene_model.model, self._poses.geom_ids, self._poses.names)
        self._ticks = TickSamples(
            self.rec,
            int(chunk_rows),
            int(trail_block_rows),
            int(trail_stride),
            float(force_scale_m_per_n),
        )
        self._robot_due = Decimator(self.log_every_s)
        self._tick_due = Decimator(self.log_every_s)
        self._distance_due = Decimator(self.log_every_s)
        self._distance_lines_shown = False  # world/distances holds lines now
        self._distance_plots = DistanceScalars(self.rec, int(chunk_rows))
        self._collisions = CollisionLog(self.log_every_s, int(max_collision_points))
        self._step_keys: set[str] = set()
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        declare_tick_series(self.rec)

    def __enter__(self) -> EpisodeRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------------------------
    # Static scene.

    def log_static(self) -> None:
        """Log the floor grid, the obstacles and the robot's geom shapes (all static)."""
        self._check_open()
        log_static_scene(self.rec, self.scene_model.scene)
        self._poses.log_shapes()

    # ----------------------------------------------------------------------------------
    # Per-tick data (sampled every `log_every_s`, buffered): the decimation comes first,
    # so a tick that is not sampled costs one comparison.

    def log_robot(self, t_s: float, data: mujoco.MjData) -> None:
        """Sample the poses of the robot's collision geoms (every `log_every_s` of sim time).

        Args:
            t_s: Simulation time in [s].
            data: MuJoCo data after `mj_forward`/`mj_step` (reads geom_xpos, geom_xmat).
        """
        if not self._robot_due.due(t_s):
            return
        self._check_open()
        self._poses.add(t_s, data)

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
        self._ticks.add(
            t_s, com, com_ref, cop, cop_ref, left_force, right_force, left_sole, right_sole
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

        `world/distances`: a line between each pair's witness points `p1`, `p2` (k, 3) [m],
        red at contact fading to green at the activation distance [m]; `plots/distance/
        {left,right}_min` the smallest distance of each leg's pairs [m] (NaN when none is
        active); `plots/distance/active_pairs` how many pairs are active.
        """
        self._check_open()
        if not self._distance_due.due(t_s):
            return
        # the lines are cleared once when the last pair leaves, not at every empty sample
        # (an rr.log call each, about as costly as a control tick)
        if len(distance_m) or self._distance_lines_shown:
            self._at(t_s)
            log_distances(self.rec, names, p1, p2, distance_m, activation_m)
            self._distance_lines_shown = bool(len(distance_m))
        self._distance_plots.add(t_s, names, distance_m)

    # ----------------------------------------------------------------------------------
    # Per-step data and events (logged at once).

    def log_footsteps(
        self, t_s: float, footholds: Iterable[Any], *, step_over: Sequence[bool] | None = None
    ) -> None:
        """Log the footholds' sole rectangles; replaces the footholds logged before.

        Args:
            t_s: Simulation time in [s] from which these footholds hold.
            footholds: Objects with `foot` ("left" | "right"), `x`, `y`, `z` [m] and `yaw`
                [rad] of the ankle's projection on the sole (`planner.footstep_plan.Foothold`).
            step_over: One flag per foothold, true where the step swings over an obstacle
                (drawn orange and wider); None reads each foothold's `step_over`.
        """
        self._check_open()
        footholds = list(footholds)
        if step_over is None:
            flags = [bool(f.step_over) for f in footholds]
        else:
            flags = [bool(s) for s in step_over]
        archetype = footsteps_archetype(footholds, flags)
        self._at(t_s)
        self.rec.log("world/footsteps", archetype)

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
        self._at(t_s, step_index)
        log_plan(
            self.rec,
            times_s,
            com_ref=com_ref,
            left_foot_ref=left_foot_ref,
            right_foot_ref=right_foot_ref,
            cop_ref=cop_ref,
        )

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
        self._at(t_s, step_index)
        log_prediction(
            self.rec, step_index, times_s, com, soles, min_distance_m, cost_history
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
        if not self._collisions.is_due(t_s, robot_geom, other_geom):
            return
        self._at(t_s)
        self._collisions.log(self.rec, t_s, robot_geom, other_geom, depth_m, point)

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
        self._poses.flush()
        self._ticks.flush(final=True)
        self._distance_plots.flush()
        self.rec.flush()
        self.rec.disconnect()
        self._closed = True
        return self.path


def _check_sampling(
    log_every_s: float, chunk_rows: int, trail_block_rows: int, trail_stride: int
) -> None:
    """The recorder's sampling options as `EpisodeRecorder` documents them."""
    if not (math.isfinite(log_every_s) and log_every_s > 0.0):
        raise ValueError(f"log_every_s must be a finite time > 0 s, got {log_every_s!r}")
    for name, value in (
        ("chunk_rows", chunk_rows),
        ("trail_block_rows", trail_block_rows),
        ("trail_stride", trail_stride),
    ):
        if value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")


__all__ = [
    "SIM_TIME",
    "STEP",
    "EntityRows",
    "EpisodeRecorder",
    "quat_xyzw_from_mat",
    "read_entities",
    "read_rows",
    "sole_rectangle",
]
