"""What an episode measured, and its summary.json (the README states the contract).

`EpisodeTrace` gathers the measurements while the episode runs (the step records, the
controller's tick times, the CoM tracking error, the foothold errors, the video frames);
`episode_summary` turns them, the end conditions and the collision monitor's findings into
the summary, and `write_outputs` writes summary.json, the recording's collisions and the
video. The wall-clock fields (`wall_time_s`, the steps' `plan_time_s` and
`predict_time_s`, `metrics.real_time_factor`, `metrics.tick_us_median`) differ between two
runs of the same deterministic episode; everything else repeats.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from planner.footstep_plan import Foothold, goal_reached
from scenes import Pose2D
from sim.end_conditions import EndConditions
from sim.episode_setup import VIDEO_FPS, EpisodeSetup


@dataclass
class EpisodeTrace:
    """The measurements of a running episode.

    Attributes:
        steps: summary.json's step records, one per walking step, in order.
        rejected_steps: records of steps planned but not executed because no feasible set
            was found for them (`sim.step_planning`); summary.json's `rejected_steps`.
        step_details: In-memory detail per optimised step (`sim.step_planning.StepDetail`).
        tick_times: Wall time of each `WholeBodyController.tick` [s].
        com_err2: Per tick, the squared distance of the CoM from its reference [m^2].
        foothold_err: Per touch-down, the horizontal distance of the sole from its foothold [m].
        frames: Video frames (RGB images), `VIDEO_FPS` per second of sim time.
        next_frame_t: Sim time of the next video frame [s].
    """

    steps: list[dict] = field(default_factory=list)
    rejected_steps: list[dict] = field(default_factory=list)
    step_details: list = field(default_factory=list)
    tick_times: list[float] = field(default_factory=list)
    com_err2: list[float] = field(default_factory=list)
    foothold_err: list[float] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    next_frame_t: float = 0.0


def sole_footholds(data: mujoco.MjData) -> dict[str, Foothold]:
    """Where the simulated robot's sole sites are now, as footholds (world [m], yaw [rad])."""
    sites = {foot: data.site(f"lola/{foot}_sole") for foot in ("left", "right")}
    return {
        foot: Foothold(foot, *site.xpos, math.atan2(site.xmat[3], site.xmat[0]))
        for foot, site in sites.items()
    }


def episode_summary(
    setup: EpisodeSetup,
    trace: EpisodeTrace,
    ends: EndConditions,
    commands_applied: list[dict],
    goal: Pose2D,
    wall_s: float,
) -> dict:
    """summary.json of an episode that ended: judged against the final `goal` (the last
    command's, if any changed it); `wall_s` [s] the episode's wall time."""
    data = setup.data
    feet = sole_footholds(data)
    reached = (not ends.fell) and goal_reached(feet["left"], feet["right"], goal)
    collisions = [
        {
            "time_s": round(c.time_s, 4),
            "robot_geom": c.robot_geom,
            "other_geom": c.other_geom,
            "depth_m": round(c.depth_m, 5),
        }
        for c in setup.monitor.collisions
    ]
    return {
        "scene": setup.scene.name,
        "seed": setup.seed,
        "reached_goal": bool(reached),
        "fell": ends.fell,
        "stop_reason": ends.stop_reason,
        "stop_message": ends.message,
        # the user ended the run (Ctrl-C): what follows is partial
        "interrupted": ends.stop_reason == "interrupted",
        "expect": setup.scene.expect,
        "collisions": collisions,
        "steps": trace.steps,
        "rejected_steps": trace.rejected_steps,
        "commands_applied": commands_applied,
        "sim_time_s": round(float(data.time), 4),
        "wall_time_s": round(wall_s, 3),
        "stabilizer": setup.options.stabilizer,
        "metrics": _metrics(setup, trace, wall_s),
    }


def _metrics(setup: EpisodeSetup, trace: EpisodeTrace, wall_s: float) -> dict:
    """summary.json's `metrics`."""
    tick_times, com_err2, foothold_err = trace.tick_times, trace.com_err2, trace.foothold_err
    return {
        "real_time_factor": round(float(setup.data.time) / wall_s, 3),
        "tick_us_median": round(float(np.median(tick_times)) * 1e6, 1) if tick_times else None,
        "com_rms_error_m": round(float(np.sqrt(np.mean(com_err2))), 5) if com_err2 else None,
        "foothold_error_m_mean": round(float(np.mean(foothold_err)), 5)
        if foothold_err
        else None,
        "foothold_error_m_max": round(float(np.max(foothold_err)), 5) if foothold_err else None,
        "min_clearance_m": {k: round(v, 4) for k, v in setup.monitor.min_clearance_m.items()},
        # the largest excursion of a MuJoCo joint past its margined range (<= 0: inside)
        "joint_limit_excess_deg": setup.joints.worst(),
        "budget_overruns": _budget_overruns(setup, trace),
        "executed_infeasible_steps": executed_infeasible(trace.steps),
    }


def executed_infeasible(steps: list[dict]) -> list[dict]:
    """The executed steps (summary.json records) whose predicted set was infeasible, each
    {"index", "reason"}: the prediction's reason (`joint_limit`, `collision`, ...) of the set
    executed (`feasible_opt`: the optimised one, also with `--no-optimize`, where it is the
    reference)."""
    out = []
    for s in steps:
        if s.get("feasible_opt") is False:
            reason = s.get("reason_opt", s.get("reason_ref", ""))
            out.append({"index": s["index"], "reason": reason})
    return out


def _budget_overruns(setup: EpisodeSetup, trace: EpisodeTrace) -> int | None:
    """Walking steps (not `standing`) whose planning took longer than their budget
    (`sim.planning_budget`); None when the budgets count integrations (deterministic)."""
    optimizer = setup.options.optimizer
    if optimizer is not None and optimizer.deterministic:
        return None
    steps = trace.steps + trace.rejected_steps
    return sum(1 for s in steps if not s["standing"] and s["plan_time_s"] > s["budget_s"])


def write_outputs(setup: EpisodeSetup, trace: EpisodeTrace, summary: dict) -> dict[str, Path]:
    """Write summary.json, close the recording (with the collisions) and write the video;
    the files written, by kind ("summary", "recording", "video")."""
    out = setup.out_dir
    files = {"summary": out / "summary.json"}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    recorder = setup.recorder
    if recorder is not None:
        for c in setup.monitor.collisions:
            recorder.log_collision(c.time_s, c.robot_geom, c.other_geom, c.depth_m, c.point_world)
        files["recording"] = recorder.close()
    if setup.renderer is not None:
        import imageio.v3 as iio

        setup.renderer.close()
        if trace.frames:  # none when Ctrl-C came before the first tick
            iio.imwrite(out / "video.mp4", np.stack(trace.frames), fps=VIDEO_FPS, codec="libx264")
            files["video"] = out / "video.mp4"
    return files
