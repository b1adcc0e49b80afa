"""One episode: plan before every step, execute it in MuJoCo, record, summarise.

Data flow: scene -> planning unit (footsteps, eq. 9, pattern) -> controller (eq. 10 at
1.5 ms, stabiliser on the simulated sensors) -> MuJoCo (3 physics steps of 0.5 ms per
tick) -> collision monitor, recording, summary.

Scene commands (`[[commands]]`): before every step's planning, every command whose time has
come (time <= sim time) and that has not been applied yet is applied, in time order (equal
times in file order): it replaces the goal used for planning and for the goal checks, and/or
the desired speed of eq. (9). A command's effect therefore starts with the next step planned
after its time (standing at a goal, the robot plans again after each stop pattern, 1.7 s).
summary.json's `commands_applied` lists, per applied command, its time, the sim time it was
applied at and the index of the first step planned with it (None if no step followed).

Moving obstacles (`velocity` on an obstacle): every control tick (1.5 ms) the obstacle's
MuJoCo mocap body is put at pos + v t (t: the sim time at the start of the tick) and the
controller's collision model is told the same pose before the controller's tick, so the
whole-body avoidance and the collision monitor (which reads MuJoCo's geometry) see where the
obstacle is. The footstep planner and the prediction see a snapshot: before every step's
planning they get the obstacles where they are at that sim time, without extrapolating the
motion over the step. Static scenes are not touched (no planner update, no per-tick moves).

The episode ends
- with `goal` when the footstep plan has reached the goal, the robot has come to rest and
  has stood still (CoM speed below 2 cm/s) for 1 s, and no command is pending (a command
  still to come keeps the episode going: the robot stands and plans again after every stop
  pattern until the command's time, then walks on);
- with `fell` when the upper body drops below 60 % of its nominal height, tilts more than
  45 degrees, or a robot geom other than the soles and toes touches the floor;
- with `time_limit` at the sim-time limit: 30 s + 3 x (straight distance to the goal) / v_des
  + 5 s per radian of goal yaw change, unless `--time-limit` says otherwise; with commands,
  the largest over the commands of (command time + the same sum over the path start ->
  goal -> each commanded goal so far, with the slowest v_des so far).
- `unreachable` (no path to the goal) also waits for pending commands, as `goal` does; in a
  scene with moving obstacles a blocked way may open again, so the robot stands and plans
  again until the time limit instead.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from optimizer.replan import optimise_with_replans
from optimizer.rollout import fill_reference
from optimizer.step_optimizer import StepOptimizer, StepOptimizerConfig
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.explicit_footsteps import ExplicitFootsteps
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import Foothold, goal_reached, other_foot
from planner.mass_model import mass_model_from_robot
from planner.planning_unit import PlanningUnit
from planner.walking_pattern import WalkingConfig, standing_state, transform_state
from robot.collision_model import CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import UPPER_BODY_BODIES
from scenes import Command, Scene
from sim.collision_monitor import CollisionMonitor
from sim.controller import CONTROL_PERIOD_S, WholeBodyController
from sim.scene_builder import ObstacleMotion, compile_scene, reset
from sim.sensors import Sensors
from sim.stabilizer import Stabilizer, StabilizerConfig

FALL_HEIGHT_FRACTION = 0.6
FALL_TILT_RAD = math.radians(45.0)
STILL_SPEED_MPS = 0.02
STILL_TIME_S = 1.0
VIDEO_FPS = 30
#: How often the planner is asked again for a step whose parameters cannot be repaired.
MAX_REPLANS = 2
#: A replanned step is adopted only if it brings its foot at least this much nearer the goal.
MIN_REPLAN_PROGRESS_M = 0.25
VIDEO_SIZE = (640, 480)


def _replan_search_s(footsteps) -> float:
    """Most wall time a replanning search of `footsteps` takes [s] (0: no search, or one
    bounded by expansions only, `--deterministic`)."""
    return footsteps.replan_search_s


@dataclass(frozen=True)
class EpisodeOptions:
    """Options of `lola run` (see the README)."""

    out_dir: Path
    seed: int | None = None  # None: the scene's seed
    video: bool = False
    stabilizer: bool = True
    avoidance: bool = True
    record: bool = True
    time_limit_s: float | None = None
    progress: bool = True
    walking: WalkingConfig = field(default_factory=WalkingConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    stabilizer_config: StabilizerConfig = field(default_factory=StabilizerConfig)
    #: Prediction and optimisation before every step; None: neither (pattern as planned).
    optimizer: StepOptimizerConfig | None = field(default_factory=StepOptimizerConfig)


@dataclass
class StepDetail:
    """In-memory detail of one step (for reports and plots; not part of summary.json)."""

    index: int
    swing_foot: str
    t_s: np.ndarray  # (n,) prediction grid [s]
    swing_ref_m: np.ndarray  # (n, 3) swing sole path of the heuristic set (planned)
    swing_opt_m: np.ndarray  # (n, 3) swing sole path of the chosen set (planned)
    predicted_soles_m: np.ndarray  # (n - 1, 2, 3) predicted soles of the chosen set
    predicted_min_distance_m: np.ndarray  # (n - 1,) predicted closest obstacle distance
    cost_history: list[float]
    q_start: np.ndarray | None = None  # ideal model at the step's start (pinocchio q)
    state: object = None  # the PatternState the step was planned from
    plan: object = None  # the planning unit's StepPlan


@dataclass
class EpisodeResult:
    summary: dict
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    step_details: list[StepDetail] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """What `--check` asks: no fall, no collision, and the expected outcome (the goal
        reached, or for a scene with `expect = "unreachable"` the unreachable stop)."""
        s = self.summary
        if s["fell"] or s["collisions"]:
            return False
        if s.get("expect") == "unreachable":
            return s["stop_reason"] == "unreachable"
        return bool(s["reached_goal"])


def _progress_m(feet: dict, foothold: Foothold, goal) -> float:
    """How much closer to the goal the foot gets with this foothold [m]."""
    before = feet[foothold.foot]
    return math.hypot(goal.x - before.x, goal.y - before.y) - math.hypot(
        goal.x - foothold.x, goal.y - foothold.y
    )


def _step_scalars(record: dict) -> dict[str, float]:
    """The numbers of a step plotted at `plots/step/<key>` in the recording."""
    out = {
        "plan_time_s": record["plan_time_s"],
        "budget_s": record["budget_s"],
        "step_time_s": record["step_time_s"],
    }
    if "search_expansions" in record:
        out["search_expansions"] = record["search_expansions"]
    for key in ("cost_ref", "cost_opt"):
        if key in record and math.isfinite(record[key]):
            out[key] = record[key]
    return out


def _step_text(record: dict) -> str:
    """One line on a step for the recording's `log/steps`."""
    f = record["target"]

    def params(p: dict) -> str:
        return ", ".join(
            f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {[round(x, 3) for x in v]}"
            for k, v in p.items()
        )

    text = (
        f"{record['swing_foot']} foot to ({f[0]:.3f}, {f[1]:.3f}) m, yaw {f[3]:.3f} rad; "
        f"T_step {record['step_time_s']:.3f} s; plan {record['plan_time_s']:.3f} s of "
        f"{record['budget_s']:.3f} s"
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
    return text


def commands_in_time_order(scene: Scene) -> list[Command]:
    """The scene's commands sorted by time (stable: equal times keep the file's order)."""
    return sorted(scene.commands, key=lambda c: c.time_s)


def default_time_limit_s(scene: Scene) -> float:
    """The sim-time limit [s] (module docstring): 30 s + 3 x distance / v_des + 5 s per radian
    of turn, for the scene's goal, and from each command's time on for the goals so far."""
    dist = math.hypot(scene.goal.x - scene.start.x, scene.goal.y - scene.start.y)
    dyaw = abs(math.remainder(scene.goal.yaw - scene.start.yaw, 2 * math.pi))
    limit = 30.0 + 3.0 * dist / scene.velocity_mps + 5.0 * dyaw
    goal, v_min = scene.goal, scene.velocity_mps
    for c in commands_in_time_order(scene):
        if c.goal is not None:
            dist += math.hypot(c.goal.x - goal.x, c.goal.y - goal.y)
            dyaw += abs(math.remainder(c.goal.yaw - goal.yaw, 2 * math.pi))
            goal = c.goal
        if c.velocity_mps is not None:
            v_min = min(v_min, c.velocity_mps)
        limit = max(limit, c.time_s + 30.0 + 3.0 * dist / v_min + 5.0 * dyaw)
    return limit


def _first_swing_foot(scene: Scene, goal=None) -> str:
    """Lead with the foot on the side the robot goes to (left when straight ahead); `goal`:
    the goal of the first plan (default: the scene's)."""
    goal = scene.goal if goal is None else goal
    c, s = math.cos(scene.start.yaw), math.sin(scene.start.yaw)
    dx, dy = goal.x - scene.start.x, goal.y - scene.start.y
    lateral = -s * dx + c * dy
    dyaw = math.remainder(goal.yaw - scene.start.yaw, 2 * math.pi)
    if abs(lateral) > 0.05:
        return "left" if lateral > 0 else "right"
    if abs(dyaw) > 0.05:
        return "left" if dyaw > 0 else "right"
    return "left"


def _apply_model_error(model: mujoco.MjModel, scene: Scene) -> None:
    scale = scene.model_error.upper_body_mass_scale
    if scale == 1.0:
        return
    for name in UPPER_BODY_BODIES:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "lola/" + name)
        model.body_mass[b] *= scale
        model.body_inertia[b] *= scale
    mujoco.mj_setConst(model, mujoco.MjData(model))  # derived masses (subtree, armature)


def run_episode(scene: Scene, options: EpisodeOptions) -> EpisodeResult:
    """Run one episode of `scene` and write summary.json (and recording, video)."""
    wall0 = time.perf_counter()
    seed = scene.seed if options.seed is None else options.seed
    rng = np.random.default_rng(seed)
    out = Path(options.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sm = compile_scene(scene)
    model = sm.model
    _apply_model_error(model, scene)
    data = mujoco.MjData(model)
    reset(sm, data)
    n_sub = int(round(CONTROL_PERIOD_S / model.opt.timestep))

    # --- the robot's software: ideal model, planner, controller, stabiliser -------------
    control = replace(options.control, avoidance=options.avoidance and options.control.avoidance)
    pin_model = load_pin_model()
    law = ControlLaw(control, pin_model, collision=CollisionModel(pin_model, scene))
    q0 = mj_to_pin_q(data.qpos)
    law.kinematics(q0)
    feet = {}
    for k, foot in enumerate(("left", "right")):
        M = law.data.oMf[law.sole_frames[k]]
        yaw = math.atan2(M.rotation[1, 0], M.rotation[0, 0])
        feet[foot] = Foothold(foot, *M.translation, yaw)
    config = options.walking
    masses = mass_model_from_robot(law.model)
    deterministic = options.optimizer is not None and options.optimizer.deterministic
    if scene.footsteps:
        footsteps = ExplicitFootsteps(scene.footsteps, floor_z=0.0)
    elif scene.obstacles:
        footsteps = AStarFootsteps(scene.obstacles, config=AStarConfig(deterministic=deterministic))
    else:
        footsteps = FreeSpaceFootsteps()
    unit = PlanningUnit(
        footsteps,
        config,
        masses,
        step_time_min_s=scene.step_time_min_s,
        step_time_max_s=scene.step_time_max_s,
        velocity_mps=scene.velocity_mps,
        control_period_s=CONTROL_PERIOD_S,
    )
    controller = WholeBodyController(law, model, q0, CONTROL_PERIOD_S)
    step_optimizer = None
    if options.optimizer is not None:
        predict_law = ControlLaw(control, pin_model, collision=CollisionModel(pin_model, scene))
        step_optimizer = StepOptimizer(predict_law, config, masses, options.optimizer)
    sensors = Sensors(model, rng)
    stabilizer = Stabilizer(options.stabilizer_config, masses, enabled=options.stabilizer)
    monitor = CollisionMonitor(sm)
    recorder = None
    if options.record:
        from sim.recording import EpisodeRecorder

        recorder = EpisodeRecorder(out / "recording.rrd", sm)
        recorder.log_static()
    renderer, frames = None, []
    if options.video:
        from sim.render import SceneRenderer

        renderer = SceneRenderer(model, *VIDEO_SIZE)

    torso = sm.robot_id(mujoco.mjtObj.mjOBJ_BODY, "torso")
    sole_sites = [sm.robot_id(mujoco.mjtObj.mjOBJ_SITE, f"{f}_sole") for f in ("left", "right")]
    torso_z0 = float(data.xpos[torso][2])
    pushes = [
        (p.time_s, p.time_s + p.duration_s, np.asarray(p.force_n, float)) for p in scene.pushes
    ]
    time_limit = options.time_limit_s or default_time_limit_s(scene)
    ref = TaskReference.zeros()
    state = standing_state(0.0, law.com_m.copy(), feet, config)
    goal = scene.goal
    # commands: pending in time order; the first plan already uses those at t = 0
    pending = commands_in_time_order(scene)
    commands_applied: list[dict] = []
    swing_foot = _first_swing_foot(
        scene, next((c.goal for c in reversed(pending) if c.time_s <= 0.0 and c.goal), None)
    )
    # moving obstacles: mocap bodies driven to pos + v t (see the module docstring)
    motion = ObstacleMotion(sm, data)

    steps_out: list[dict] = []
    step_details: list[StepDetail] = []
    tick_times: list[float] = []
    com_err2: list[float] = []
    foothold_err: list[float] = []
    stop_reason, fell = None, False
    stop_message = ""
    still_since = None
    next_frame_t = 0.0
    bar = tqdm(
        total=round(time_limit, 1),
        unit="sim s",
        disable=not options.progress,
        desc=scene.name,
        leave=False,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} sim s",
    )
    step_index = 0
    while stop_reason is None:
        # --- what the next step's planning sees: due commands, obstacles where they are now
        while pending and pending[0].time_s <= data.time:
            command = pending.pop(0)
            if command.goal is not None:
                goal = command.goal
            if command.velocity_mps is not None:
                unit.set_velocity(command.velocity_mps)
            commands_applied.append(
                {
                    "time_s": command.time_s,
                    "applied_at_s": round(float(data.time), 4),
                    "step_index": step_index,
                }
            )
        if motion.active:
            # a snapshot at planning time, not extrapolated over the step
            footsteps.update_obstacles(motion.snapshot(float(data.time)))
            if step_optimizer is not None:
                motion.move(data, float(data.time), (step_optimizer.law.collision,))
        t_planning = time.perf_counter()
        plan = unit.plan(state, swing_foot, goal)
        stats = footsteps.last_stats  # the search of the plan executed
        pattern = plan.pattern
        if not plan.is_stop:
            still_since = None  # walking (again, after a command): a new rest must be seen
            f = plan.params[0].foothold
            record = {
                "index": step_index,
                "swing_foot": f.foot,
                "target": [f.x, f.y, f.z, f.yaw],
                "step_time_s": plan.params[0].step_time_s,
                "plan_time_s": plan.plan_time_s,
                "params_ref": {
                    "dz": plan.params[0].movement.dz_m,
                    "dy": plan.params[0].movement.dy_m,
                    "H": plan.params[0].movement.com_height_m,
                },
            }
            if step_optimizer is not None:
                # one budget for all of the step's planning: the A* and pattern already
                # spent, this optimisation and the replans below
                step_budget = step_optimizer.budget(
                    plan.params[0].step_time_s, time.perf_counter() - t_planning
                )

                # (the closures are called within this iteration; defaults bind its values)
                def replan(asked, st=state, sw=swing_foot, g=goal, foot=f.foot):
                    footsteps.exclude((st.feet[other_foot(foot)], asked.params[0].foothold))
                    alternative = unit.plan(st, sw, g)
                    if alternative.is_stop or alternative.params[0].foothold.foot != foot:
                        return None
                    return alternative

                def optimise(p, st=state, b=step_budget):
                    return step_optimizer.run(controller.q, st, p, b)

                def adopt(p, st=state, g=goal):
                    # a shuffle in place would only meet the same obstacle again next step
                    return _progress_m(st.feet, p.params[0].foothold, g) >= MIN_REPLAN_PROGRESS_M

                outcome = optimise_with_replans(
                    plan,
                    optimise,
                    replan,
                    adopt,
                    step_budget,
                    _replan_search_s(footsteps),
                    MAX_REPLANS,
                    enabled=options.optimizer.optimize and footsteps.supports_exclusions,
                )
                replans = outcome.replans
                if outcome.plan is not plan:
                    plan, opt = outcome.plan, outcome.opt
                    stats = footsteps.last_stats
                    f = plan.params[0].foothold
                    record["target"] = [f.x, f.y, f.z, f.yaw]
                    record["step_time_s"] = plan.params[0].step_time_s
                else:
                    opt = outcome.opt
                if replans:
                    # exclusions hold for this step's question only; when nothing feasible was
                    # found the original (best predicted) set is executed
                    footsteps.clear_exclusions()
                record["replans"] = replans
                pattern = opt.pattern
                r = opt.result
                k = ("left", "right").index(f.foot)
                t_pred = r.prediction_opt.t_s
                step_details.append(
                    StepDetail(
                        index=step_index,
                        swing_foot=f.foot,
                        t_s=t_pred,
                        swing_ref_m=r.prediction_ref.pattern.sample(t_pred).foot_pos_m[:, k],
                        swing_opt_m=r.prediction_opt.pattern.sample(t_pred).foot_pos_m[:, k],
                        predicted_soles_m=r.prediction_opt.soles_m,
                        predicted_min_distance_m=r.prediction_opt.min_env_distance_m,
                        cost_history=list(r.cost_history),
                        q_start=controller.q.copy(),
                        state=state,
                        plan=plan,
                    )
                )
                if recorder is not None:
                    recorder.log_prediction(
                        pattern.t_start_s,
                        step_index,
                        t_pred,
                        r.prediction_opt.com_m,
                        r.prediction_opt.soles_m,
                        r.prediction_opt.min_env_distance_m,
                        r.cost_history,
                    )
                record.update(
                    {
                        # all of the step's planning: A*, pattern, prediction,
                        # optimisation, and the replans asked for it
                        "plan_time_s": time.perf_counter() - t_planning,
                        "params_ref": opt.params_ref,
                        "params_opt": opt.params_opt,
                        "cost_ref": r.cost_ref,
                        "cost_opt": r.cost_opt,
                        "iterations": r.iterations,
                        "accepted_steps": r.accepted_steps,
                        "feasible_ref": r.feasible_ref,
                        "reason_ref": r.reason_ref,
                        "feasible_opt": r.feasible_opt,
                        "reinit": r.reinit,
                        "predict_time_s": r.predict_time_s,
                        "integrations": r.integrations,
                        "cost_history": r.cost_history,
                    }
                )
            if stats is not None:
                record["search_expansions"] = stats.expansions
                record["search_committed"] = stats.committed
            if options.optimizer is not None and options.optimizer.budget_s is not None:
                record["budget_s"] = options.optimizer.budget_s
            else:
                record["budget_s"] = record["step_time_s"]
            if recorder is not None:
                recorder.log_step(
                    step_index,
                    pattern.t_start_s,
                    _step_text(record),
                    _step_scalars(record),
                )
            steps_out.append(record)
        if recorder is not None:
            hs = pattern.horizon_samples()
            recorder.log_plan(
                pattern.t_start_s,
                step_index,
                hs.t_s,
                hs.com_pos_m,
                hs.foot_pos_m[:, 0],
                hs.foot_pos_m[:, 1],
                hs.cop_m,
            )
            recorder.log_footsteps(pattern.t_start_s, list(plan.footsteps.footholds))
        times = pattern.control_times(CONTROL_PERIOD_S)
        samples = pattern.sample(times)
        stabilizer.start_step(pattern)
        for i in range(times.size):
            t = float(times[i])
            fill_reference(samples, i, ref)
            readings = sensors.read(data)
            stabilizer.update(t, ref, samples, i, readings)
            # moving obstacles to where they are at this tick (MuJoCo and the controller)
            motion.move(data, float(data.time), (law.collision,))
            w0 = time.perf_counter()
            ctrl = controller.tick(ref)
            tick_times.append(time.perf_counter() - w0)
            data.ctrl[:] = ctrl
            force = np.zeros(3)
            for t0, t1, fvec in pushes:
                if t0 <= data.time < t1:
                    force += fvec
            data.xfrc_applied[torso, :3] = force
            for _ in range(n_sub):
                mujoco.mj_step(model, data)
            monitor.update(data.time, data)
            com = data.subtree_com[torso]
            com_err2.append(float(np.sum((com - samples.com_pos_m[i]) ** 2)))
            if recorder is not None:
                recorder.log_robot(data.time, data)
                res = law.distances
                if res is not None and law.collision is not None:
                    recorder.log_distances(
                        data.time,
                        res.names,
                        res.p1,
                        res.p2,
                        res.distance_m,
                        law.config.activation_distance_m,
                    )
                recorder.log_tick(
                    data.time,
                    com=com,
                    com_ref=samples.com_pos_m[i],
                    cop=readings.cop_m,
                    cop_ref=samples.cop_m[i],
                    left_force=readings.force_n[0],
                    right_force=readings.force_n[1],
                    left_sole=data.site_xpos[sole_sites[0]],
                    right_sole=data.site_xpos[sole_sites[1]],
                )
            if renderer is not None and data.time >= next_frame_t:
                frames.append(renderer.render(data, camera="track"))
                next_frame_t += 1.0 / VIDEO_FPS
            # --- end conditions -----------------------------------------------------------
            R = data.xmat[torso].reshape(3, 3)
            tilt = math.acos(max(-1.0, min(1.0, R[2, 2])))
            if (
                data.xpos[torso][2] < FALL_HEIGHT_FRACTION * torso_z0
                or tilt > FALL_TILT_RAD
                or monitor.floor_touch(data)
            ):
                stop_reason, fell = "fell", True
                break
            if data.time >= time_limit:
                stop_reason = "time_limit"
                break
            if plan.is_stop:
                speed = float(np.linalg.norm(data.subtree_linvel[torso][:2]))
                if speed < STILL_SPEED_MPS:
                    still_since = data.time if still_since is None else still_since
                    if data.time - still_since >= STILL_TIME_S and not pending:
                        if plan.footsteps.reached_goal:
                            stop_reason = "goal"
                        elif not motion.active:  # (else a moving obstacle may open the
                            # way again: stand and plan again, up to the time limit)
                            stop_reason = "unreachable"
                            stop_message = (
                                f"goal unreachable ({plan.footsteps.reason}): the robot stopped "
                                "in a stable stance"
                            )
                        break
                else:
                    still_since = None
        bar.update(round(data.time - bar.n, 2))
        if stop_reason is not None:
            break
        if not plan.is_stop:
            # touch-down: where did the swing foot land?
            f = plan.params[0].foothold
            sole = data.site(f"lola/{f.foot}_sole").xpos
            foothold_err.append(float(np.hypot(sole[0] - f.x, sole[1] - f.y)))
            footsteps.step_taken()
            state = pattern.end_state()
            # localisation: move the plan onto where the landed (next stance) foot really is
            site = data.site(f"lola/{f.foot}_sole")
            real_yaw = math.atan2(site.xmat[3], site.xmat[0])
            ideal = state.feet[f.foot]
            dyaw = math.remainder(real_yaw - ideal.yaw, 2 * math.pi)
            c, s_ = math.cos(dyaw), math.sin(dyaw)
            t_xy = np.array(
                [
                    site.xpos[0] - (c * ideal.x - s_ * ideal.y),
                    site.xpos[1] - (s_ * ideal.x + c * ideal.y),
                ]
            )
            state = transform_state(state, dyaw, t_xy)
            controller.re_anchor(dyaw, t_xy)
            swing_foot = other_foot(f.foot)
            step_index += 1
        else:
            state = pattern.end_state()
            if (
                not plan.footsteps.reached_goal
                and stop_reason is None
                and not pending
                and not motion.active
            ):
                stop_reason = "unreachable"
                stop_message = f"goal unreachable ({plan.footsteps.reason})"
    bar.close()

    # --- results -------------------------------------------------------------------------
    final = {foot: data.site(f"lola/{foot}_sole") for foot in ("left", "right")}
    feet_now = {
        foot: Foothold(
            foot, *final[foot].xpos, math.atan2(final[foot].xmat[3], final[foot].xmat[0])
        )
        for foot in final
    }
    # judged against the final goal (the last command's, if any changed it)
    reached = (not fell) and goal_reached(feet_now["left"], feet_now["right"], goal)
    for entry in commands_applied:
        if entry["step_index"] >= len(steps_out):
            entry["step_index"] = None  # no step was planned after it
    wall = time.perf_counter() - wall0
    collisions = [
        {
            "time_s": round(c.time_s, 4),
            "robot_geom": c.robot_geom,
            "other_geom": c.other_geom,
            "depth_m": round(c.depth_m, 5),
        }
        for c in monitor.collisions
    ]
    summary = {
        "scene": scene.name,
        "seed": seed,
        "reached_goal": bool(reached),
        "fell": fell,
        "stop_reason": stop_reason,
        "stop_message": stop_message,
        "expect": scene.expect,
        "collisions": collisions,
        "steps": steps_out,
        "commands_applied": commands_applied,
        "sim_time_s": round(float(data.time), 4),
        "wall_time_s": round(wall, 3),
        "stabilizer": options.stabilizer,
        "metrics": {
            "real_time_factor": round(float(data.time) / wall, 3),
            "tick_us_median": round(float(np.median(tick_times)) * 1e6, 1) if tick_times else None,
            "com_rms_error_m": round(float(np.sqrt(np.mean(com_err2))), 5) if com_err2 else None,
            "foothold_error_m_mean": round(float(np.mean(foothold_err)), 5)
            if foothold_err
            else None,
            "foothold_error_m_max": round(float(np.max(foothold_err)), 5) if foothold_err else None,
            "min_clearance_m": {k: round(v, 4) for k, v in monitor.min_clearance_m.items()},
        },
    }
    files = {"summary": out / "summary.json"}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if recorder is not None:
        for c in monitor.collisions:
            recorder.log_collision(c.time_s, c.robot_geom, c.other_geom, c.depth_m, c.point_world)
        files["recording"] = recorder.close()
    if renderer is not None:
        import imageio.v3 as iio

        renderer.close()
        iio.imwrite(out / "video.mp4", np.stack(frames), fps=VIDEO_FPS, codec="libx264")
        files["video"] = out / "video.mp4"
    return EpisodeResult(summary, out, files, step_details)
