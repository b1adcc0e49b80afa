"""One episode: plan before every step, execute it in MuJoCo, record, summarise.

Data flow: scene -> planning unit (footsteps, eq. 9, pattern) -> controller (eq. 10 at
1.5 ms, stabiliser on the simulated sensors) -> MuJoCo (3 physics steps of 0.5 ms per
tick) -> collision monitor, recording, summary.

The episode in its parts, one module each:
- set-up (`sim.episode_setup`): the simulated world, the robot's software and the outputs;
- scene commands (`sim.commands`): before every step's planning, every command whose time
  has come is applied (new goal and/or desired speed); its effect therefore starts with
  the next step planned after its time (standing at a goal, the robot plans again after
  each stop pattern, 1.7 s);
- per-step planning (`sim.step_planning`): footsteps, pattern, prediction and
  optimisation, with the obstacles as a snapshot at planning time;
- the tick loop and the touch-down (`sim.step_execution`): the step executed at 1.5 ms,
  moving obstacles moved every tick, the head turned to the ground ahead on the plan
  (`sim.head_gaze`, aimed once per step), localisation at touch-down;
- end conditions (`sim.end_conditions`): goal, fell, time_limit, unreachable;
- the summary (`sim.summary`): summary.json, the recording's collisions, the video (its
  frames with the goal, the planned footholds and a caption: `sim.episode_video`).

Moving obstacles (`velocity` on an obstacle): every control tick the obstacle's MuJoCo
mocap body is put at pos + v t and the controller's collision model is told the same pose;
the footstep planner and the prediction see a snapshot before every step's planning.
Static scenes are not touched (no planner update, no per-tick moves).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from planner.footstep_plan import other_foot
from scenes import Scene
from scenes.surfaces import surface_height_m
from sim.commands import CommandQueue, commands_in_time_order
from sim.end_conditions import EndConditions, default_time_limit_s
from sim.episode_setup import EpisodeOptions, first_swing_foot, set_up_episode
from sim.joint_monitor import JOINT_EXCESS_TOLERANCE_DEG
from sim.progress import ProgressMonitor
from sim.run_progress import RunProgress
from sim.step_execution import run_ticks, touch_down
from sim.step_planning import StepDetail, plan_step
from sim.summary import EpisodeTrace, episode_summary, write_outputs


class EpisodeInterrupted(KeyboardInterrupt):
    """Ctrl-C ended an episode; `result` holds its partial outputs (summary.json marked
    ``"interrupted": true``). A KeyboardInterrupt still: a caller that does not catch it
    (a suite, a report) stops as before."""

    def __init__(self, result: EpisodeResult) -> None:
        super().__init__(result.summary["stop_message"])
        self.result = result


@dataclass
class EpisodeResult:
    """What `run_episode` returns: the summary (summary.json's content), the output folder,
    the files written by kind ("summary", "recording", "video") and each optimised step's
    in-memory detail."""

    summary: dict
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    step_details: list[StepDetail] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """What `--check` asks: no fall, no collision, every simulated joint within
        `JOINT_EXCESS_TOLERANCE_DEG` of its margined range, and the expected outcome (the
        goal reached, or for a scene with `expect = "unreachable"` the unreachable stop)."""
        s = self.summary
        if s["fell"] or s["collisions"]:
            return False
        if s["metrics"]["joint_limit_excess_deg"]["deg"] > JOINT_EXCESS_TOLERANCE_DEG:
            return False
        if s.get("expect") == "unreachable":
            return s["stop_reason"] == "unreachable"
        return bool(s["reached_goal"])


def standing_phase(setup, what: str) -> str:
    """The progress status of a plan made standing: `what`, with the search's own limit."""
    limit_s = setup.footsteps.standing_search_s
    return f"{what}, standing" + (f" (search up to {limit_s:g} s)" if limit_s > 0 else "")


def run_episode(scene: Scene, options: EpisodeOptions) -> EpisodeResult:
    """Run one episode of `scene` and write summary.json (and recording, video)."""
    wall0 = time.perf_counter()
    setup = set_up_episode(scene, options)
    data, motion = setup.data, setup.motion
    trace = EpisodeTrace()
    ends = EndConditions(setup.torso, setup.torso_z0, setup.monitor, setup.time_limit_s)
    commands = CommandQueue(scene)  # pending in time order; the first plan uses those at t = 0
    state, goal = setup.initial_state, scene.goal
    swing_foot = first_swing_foot(scene, commands.first_goal())
    bar = RunProgress(scene.name, options.progress)
    bar.status(standing_phase(setup, "first plan"))
    step_index = 0
    standing = True  # no step executing: the first plan, and the first after a stop
    progress = ProgressMonitor()
    try:
        while ends.stop_reason is None:
            goal = commands.apply_due(data.time, step_index, goal, setup.unit)
            if progress.stalled(state.feet, goal, motion.active) and not commands.pending:
                # stepping without getting closer: stop safely, the goal is unreachable
                plan = setup.unit.stop(state, "no_progress")
                pattern = plan.pattern
            else:
                plan, pattern = plan_step(
                    setup, trace, state, swing_foot, goal, step_index, standing, bar.status
                )
                progress.planned(plan.footsteps.reason)
                bar.planned(step_index, plan.footsteps.steps_to_goal)
            if not plan.is_stop:
                ends.walking()
            bar.status(f"walking step {step_index}" if not plan.is_stop else "standing")
            standing = plan.is_stop
            if setup.head is not None:
                setup.head.aim(pattern, goal)
            if setup.renderer is not None:
                goal_z = surface_height_m(scene.obstacles, goal.x, goal.y)
                setup.renderer.start_step(plan, pattern, goal, trace.steps, goal_z)
            shift = run_ticks(setup, trace, ends, plan, pattern, bool(commands.pending))
            if ends.stop_reason is not None:
                break
            if plan.is_stop:
                state = pattern.end_state()
                ends.after_stop(plan, bool(commands.pending), motion.active)
                if ends.stop_reason is None:
                    bar.status(standing_phase(setup, "planning again"))
            else:
                state = touch_down(setup, trace, plan, pattern, shift)
                swing_foot = other_foot(plan.params[0].foothold.foot)
                step_index += 1
                bar.walked(step_index, float(data.time))
    except KeyboardInterrupt:
        ends.interrupted(float(data.time))
    applied = commands.summary(len(trace.steps))
    summary = episode_summary(setup, trace, ends, applied, goal, time.perf_counter() - wall0)
    bar.finish(step_index, float(data.time), summary["reached_goal"], summary["stop_reason"])
    files = write_outputs(setup, trace, summary)
    result = EpisodeResult(summary, setup.out_dir, files, trace.step_details)
    if summary["interrupted"]:
        raise EpisodeInterrupted(result)
    return result


__all__ = [
    "EpisodeInterrupted",
    "EpisodeOptions",
    "EpisodeResult",
    "StepDetail",
    "commands_in_time_order",
    "default_time_limit_s",
    "run_episode",
]
