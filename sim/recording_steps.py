"""The recording's per-step data and events, logged at once (not buffered).

Per step: the footholds' sole outlines (`world/footsteps`, a step-over foothold orange and
wider), the planned trajectories (`world/plan/...`), the optimiser's prediction and cost
history (`world/predicted/...`, `plots/predicted/...`, `plots/cost/step_<k>`), and the
step's numbers and one line of text (`plots/step/<key>`, `log/steps`; `step_scalars` and
`step_text` make them from a summary.json step record). Events: the closest robot-obstacle
pairs (`world/distances`, `plots/distance/...`) and collisions (`world/collisions`,
`log/collisions`). The caller sets the stream's time before each call (see `sim.recording`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr

from robot.model import SOLE_BACK_M, SOLE_FRONT_M, SOLE_HALF_WIDTH_M
from sim.recording_style import (
    COLLISION_POINT_RADIUS_M,
    COLLISION_RGB,
    COM_PLAN_RGB,
    COM_PREDICTED_RGB,
    COP_PLAN_RGB,
    DISTANCE_FAR_RGB,
    DISTANCE_NEAR_RGB,
    DISTANCE_RADIUS_M,
    FOOT_PREDICTED_RGB,
    FOOTSTEP_LIFT_M,
    FOOTSTEP_RADIUS_M,
    LEFT_PLAN_RGB,
    LEFT_RGB,
    RIGHT_PLAN_RGB,
    RIGHT_RGB,
    SIM_TIME,
    STEP_OVER_RADIUS_M,
    STEP_OVER_RGB,
    STRIP_RADIUS_M,
)
from sim.recording_ticks import Decimator

#: The sole's outline around a foothold in the foot's frame [m] (closed: 5 corners).
_SOLE_OUTLINE = np.array(
    [
        [-SOLE_BACK_M, -SOLE_HALF_WIDTH_M],
        [SOLE_FRONT_M, -SOLE_HALF_WIDTH_M],
        [SOLE_FRONT_M, SOLE_HALF_WIDTH_M],
        [-SOLE_BACK_M, SOLE_HALF_WIDTH_M],
        [-SOLE_BACK_M, -SOLE_HALF_WIDTH_M],
    ]
)
#: The planned trajectories: entity, argument name and colour.
_PLAN_ENTITIES = (
    ("world/plan/com", "com_ref", COM_PLAN_RGB),
    ("world/plan/left_foot", "left_foot_ref", LEFT_PLAN_RGB),
    ("world/plan/right_foot", "right_foot_ref", RIGHT_PLAN_RGB),
    ("world/plan/cop", "cop_ref", COP_PLAN_RGB),
)


def sole_rectangle(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """Closed outline of a sole around a foothold (x, y, z [m], yaw [rad]). # (5, 3)"""
    c, s = math.cos(yaw), math.sin(yaw)
    local = _SOLE_OUTLINE
    out = np.empty((5, 3))
    out[:, 0] = x + c * local[:, 0] - s * local[:, 1]
    out[:, 1] = y + s * local[:, 0] + c * local[:, 1]
    out[:, 2] = z + FOOTSTEP_LIFT_M
    return out


def footsteps_archetype(footholds: Sequence[Any], step_over: Sequence[bool]) -> rr.LineStrips3D:
    """The sole outlines of `footholds` (foot, x, y, z [m], yaw [rad]), one flag each for
    a step-over (orange, wider, labelled "over"); a cleared strip when there are none."""
    if len(step_over) != len(footholds):
        raise ValueError(
            f"step_over has {len(step_over)} flags for {len(footholds)} footholds; "
            "give one flag per foothold"
        )
    strips, colors, radii, labels = [], [], [], []
    for i, (f, over) in enumerate(zip(footholds, step_over, strict=True)):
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
    if not strips:
        return rr.LineStrips3D.cleared()
    return rr.LineStrips3D(strips, colors=colors, radii=radii, labels=labels, show_labels=False)


def log_plan(rec: rr.RecordingStream, times_s: Sequence[float], **paths: np.ndarray) -> None:
    """The planned trajectories `com_ref`, `left_foot_ref`, `right_foot_ref` (n, 3) and
    `cop_ref` (n, 2 | 3) [m], world, as one line strip each (a 2-D CoP at z = 0)."""
    n = len(times_s)
    for _, name, _ in _PLAN_ENTITIES:
        widths = (2, 3) if name == "cop_ref" else (3,)
        a = np.asarray(paths[name], dtype=float)
        if a.ndim != 2 or a.shape[0] != n or a.shape[1] not in widths:
            want = " or ".join(f"({n}, {w})" for w in widths)
            raise ValueError(f"{name} has shape {a.shape}; expected {want} for {n} sample times")
        paths[name] = np.column_stack([a, np.zeros(n)]) if a.shape[1] == 2 else a
    for entity, name, color in _PLAN_ENTITIES:
        rec.log(entity, rr.LineStrips3D([paths[name]], colors=color, radii=STRIP_RADIUS_M))


def log_prediction(
    rec: rr.RecordingStream,
    step_index: int,
    times_s: Sequence[float],
    com: np.ndarray,
    soles: np.ndarray,
    min_distance_m: np.ndarray,
    cost_history: Sequence[float],
) -> None:
    """The predicted CoM (n, 3) and soles (n, 2, 3) [m] of a step, the predicted closest
    obstacle distance [m] over `times_s` [s], the cost over the optimiser's iterations."""
    com = np.asarray(com, float)
    soles = np.asarray(soles, float)
    rec.log(
        "world/predicted/com",
        rr.LineStrips3D([com], colors=COM_PREDICTED_RGB, radii=STRIP_RADIUS_M),
    )
    for k, side in enumerate(("left", "right")):
        rec.log(
            f"world/predicted/{side}_foot",
            rr.LineStrips3D([soles[:, k]], colors=FOOT_PREDICTED_RGB, radii=STRIP_RADIUS_M),
        )
    times = np.asarray(times_s, float)[: len(min_distance_m)]
    d = np.asarray(min_distance_m, float)
    d = np.where(np.isfinite(d), d, np.nan)
    rec.send_columns(
        "plots/predicted/min_distance",
        indexes=[rr.TimeColumn(SIM_TIME, duration=times)],
        columns=rr.Scalars.columns(scalars=d),
    )
    hist = np.asarray(cost_history, float)
    if hist.size:
        rec.send_columns(
            f"plots/cost/step_{step_index:03d}",
            indexes=[rr.TimeColumn("iteration", sequence=np.arange(hist.size))],
            columns=rr.Scalars.columns(scalars=hist),
        )


class DistanceScalars:
    """The distance plots' samples (each leg's smallest distance, the active pairs), buffered
    and sent with `send_columns` (a `log` call each was a tenth of an episode's ticks)."""

    ENTITIES = (
        "plots/distance/left_min",
        "plots/distance/right_min",
        "plots/distance/active_pairs",
    )

    def __init__(self, rec: rr.RecordingStream, chunk_rows: int) -> None:
        self.rec = rec
        self.buffer = np.empty((chunk_rows, 4))  # t [s], left min, right min [m], pairs
        self.n = 0

    def add(self, t_s: float, names: Sequence[tuple[str, str]], distance_m: np.ndarray) -> None:
        row = self.buffer[self.n]
        row[0] = t_s
        for c, side in ((1, "left_"), (2, "right_")):
            vals = [v for (a, _), v in zip(names, distance_m, strict=True) if a.startswith(side)]
            row[c] = min(vals) if vals else float("nan")
        row[3] = float(len(distance_m))
        self.n += 1
        if self.n == len(self.buffer):
            self.flush()

    def flush(self) -> None:
        """Send the buffered samples."""
        if not self.n:
            return
        buf = self.buffer[: self.n]
        times = [rr.TimeColumn(SIM_TIME, duration=buf[:, 0].copy())]
        for c, entity in enumerate(self.ENTITIES, start=1):
            self.rec.send_columns(
                entity, indexes=times, columns=rr.Scalars.columns(scalars=buf[:, c].copy())
            )
        self.n = 0


def log_distances(
    rec: rr.RecordingStream,
    names: Sequence[tuple[str, str]],
    p1: np.ndarray,
    p2: np.ndarray,
    distance_m: np.ndarray,
    activation_m: float,
) -> None:
    """The closest pairs' witness lines (red at contact to green at `activation_m` [m]); the
    plots of each leg's smallest distance and the pair count go through
    :class:`DistanceScalars`."""
    d = np.asarray(distance_m, dtype=float)
    k = d.size
    if k:
        u = np.clip(d / max(activation_m, 1e-9), 0.0, 1.0)[:, None]
        near, far = np.array(DISTANCE_NEAR_RGB), np.array(DISTANCE_FAR_RGB)
        colors = ((1.0 - u) * near + u * far).astype(np.uint8)
        strips = np.stack([np.asarray(p1, float), np.asarray(p2, float)], axis=1)
        labels = [f"{a}-{b} {1000 * v:.0f} mm" for (a, b), v in zip(names, d, strict=True)]
        rec.log(
            "world/distances",
            rr.LineStrips3D(strips, colors=colors, radii=DISTANCE_RADIUS_M, labels=labels),
        )
    else:
        rec.log("world/distances", rr.Clear(recursive=False))


class CollisionLog:
    """The collision points so far (the latest `max_points`), each pair at most once per
    `every_s` [s] of sim time."""

    def __init__(self, every_s: float, max_points: int) -> None:
        self.every_s = every_s
        self.max_points = max_points
        self.due: dict[tuple[str, str], Decimator] = {}
        self.points: list[np.ndarray] = []
        self.labels: list[str] = []

    def is_due(self, t_s: float, robot_geom: str, other_geom: str) -> bool:
        """Whether a contact of this pair at `t_s` [s] is logged."""
        pair = (robot_geom, other_geom)
        due = self.due.get(pair)
        if due is None:
            due = self.due[pair] = Decimator(self.every_s)
        return due.due(t_s)

    def log(
        self,
        rec: rr.RecordingStream,
        t_s: float,
        robot_geom: str,
        other_geom: str,
        depth_m: float,
        point: Sequence[float],
    ) -> None:
        """Add a contact point (3,) [m] of depth `depth_m` [m]; log the points and a line."""
        self.points.append(np.asarray(point, dtype=float).reshape(3))
        self.labels.append(f"{robot_geom} / {other_geom}")
        self.points = self.points[-self.max_points :]
        self.labels = self.labels[-self.max_points :]
        rec.log(
            "world/collisions",
            rr.Points3D(
                np.array(self.points),
                colors=COLLISION_RGB,
                radii=COLLISION_POINT_RADIUS_M,
                labels=self.labels,
                show_labels=False,
            ),
        )
        rec.log(
            "log/collisions",
            rr.TextLog(
                f"t = {t_s:.3f} s: {robot_geom} hit {other_geom}, depth {1e3 * depth_m:.1f} mm",
                level=rr.TextLogLevel.WARN,
            ),
        )


def step_scalars(record: dict) -> dict[str, float]:
    """The numbers of a summary.json step record plotted at `plots/step/<key>`; a step
    planned standing plots its planning time apart (`standing_plan_time_s`): its search has
    its own limit, not the step's budget."""
    plan_key = "standing_plan_time_s" if record.get("standing") else "plan_time_s"
    out = {
        plan_key: record["plan_time_s"],
        "budget_s": record["budget_s"],
        "step_time_s": record["step_time_s"],
    }
    if "search_expansions" in record:
        out["search_expansions"] = record["search_expansions"]
    for key in ("cost_ref", "cost_opt"):
        if key in record and math.isfinite(record[key]):
            out[key] = record[key]
    return out


def step_text(record: dict) -> str:
    """One line on a summary.json step record for `log/steps`."""
    f = record["target"]

    def params(p: dict) -> str:
        return ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {[round(x, 3) for x in v]}"
            for k, v in p.items()
        )

    if record.get("standing"):
        # planned while the robot stands: the search has its own limit (the first plan's),
        # the optimisation the step's budget after it; not a walking step's budget
        plan = (
            f"planned standing in {record['plan_time_s']:.3f} s (search with its own limit, "
            f"then optimisation within {record['budget_s']:.3f} s)"
        )
    else:
        plan = f"plan {record['plan_time_s']:.3f} s of its budget {record['budget_s']:.3f} s"
    text = (
        f"{record['swing_foot']} foot to ({f[0]:.3f}, {f[1]:.3f}) m, yaw {f[3]:.3f} rad; "
        f"T_step {record['step_time_s']:.3f} s; {plan}"
    )
    if "search_expansions" in record:
        text += f"; A* {record['search_expansions']} expansions"
        if record.get("search_committed"):
            text += " (committed plan kept)"
    text += f"; params_ref {{{params(record['params_ref'])}}}"
    if "params_opt" in record:
        text += (
            f"; params_opt {{{params(record['params_opt'])}}}; feasible_ref "
            f"{record['feasible_ref']} ({record['reason_ref']}), reinit {record['reinit']}, "
            f"accepted {record['accepted_steps']}"
        )
        if "reason_opt" in record:
            text += f", feasible_opt {record['feasible_opt']} ({record['reason_opt']})"
    return text
