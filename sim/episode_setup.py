"""Setting up an episode: the simulated world and the robot's software, ready for step 0.

The world: MuJoCo's model of the scene (with the scene's model error applied), its state
at the start pose, the sensors, the collision monitor, the moving obstacles' driver. The
robot's software: the ideal model and its control law (eq. 10) with the collision model
(eqs. 11-12), the footstep planner the scene asks for (its explicit footsteps; A* among
obstacles; free space otherwise), the planning unit (eq. 9, the walking pattern), the
whole-body controller at `robot.model.CONTROL_PERIOD_S`, the stabiliser and, unless
switched off, the step optimiser with its own control law for the prediction. The head's
gaze at the ground ahead (`sim.head_gaze`). The outputs: the recording and the video, if
asked for.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np

from optimizer.step_optimizer import StepOptimizer, StepOptimizerConfig
from planner.astar_footsteps import AStarConfig, AStarFootsteps
from planner.astar_search import check_search_area
from planner.explicit_footsteps import ExplicitFootsteps
from planner.footstep_generator import FreeSpaceFootsteps
from planner.footstep_plan import Foothold, FootstepPlanner
from planner.mass_model import mass_model_from_robot
from planner.planning_unit import PlanningUnit
from planner.walking_pattern import PatternState, WalkingConfig, standing_state
from robot.collision_model import CollisionModel
from robot.control_law import ControlConfig, ControlLaw, TaskReference
from robot.kinematics import load_pin_model, mj_to_pin_q
from robot.model import CONTROL_PERIOD_S, UPPER_BODY_BODIES
from scenes import Pose2D, Scene
from sim.collision_monitor import CollisionMonitor
from sim.commands import CommandQueue
from sim.controller import WholeBodyController
from sim.end_conditions import default_time_limit_s
from sim.exceptions import SimulationError
from sim.head_gaze import HeadGaze, HeadGazeConfig
from sim.joint_monitor import JointRangeMonitor
from sim.planning_budget import PlanningBudget
from sim.scene_builder import ObstacleMotion, SceneModel, compile_scene, reset
from sim.sensors import Sensors
from sim.stabilizer import Stabilizer, StabilizerConfig

VIDEO_FPS = 30
VIDEO_SIZE = (640, 480)


@dataclass(frozen=True)
class EpisodeOptions:
    """Options of `lola run` (see the README)."""

    out_dir: Path
    seed: int | None = None  # None: the scene's seed
    video: bool = False
    stabilizer: bool = True
    avoidance: bool = True
    #: Localise once more at each lift-off (`sim.lift_off_localisation`); False: only at
    #: touch-down.
    lift_off_localisation: bool = True
    #: The servos' torque feed-forward on the freely moving joints (`sim.servo_feedforward`);
    #: False: velocity feed-forward only.
    servo_torque_feedforward: bool = True
    record: bool = True
    time_limit_s: float | None = None
    progress: bool = True
    walking: WalkingConfig = field(default_factory=WalkingConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    stabilizer_config: StabilizerConfig = field(default_factory=StabilizerConfig)
    #: The head looks at the ground ahead on the plan (`sim.head_gaze`); None: it is held
    #: where `home` has it (looking at the horizon).
    head_gaze: HeadGazeConfig | None = field(default_factory=HeadGazeConfig)
    #: Prediction and optimisation before every step; None: neither (pattern as planned).
    optimizer: StepOptimizerConfig | None = field(default_factory=StepOptimizerConfig)
    #: The planning's wall clock [s]: the search's time limits, the budgets, `plan_time_s`
    #: (tests inject a slowed one; `sim.planning_budget`).
    clock: Callable[[], float] = time.perf_counter


@dataclass
class EpisodeSetup:
    """Everything an episode runs on (module docstring); built by `set_up_episode`."""

    scene: Scene
    options: EpisodeOptions
    seed: int
    out_dir: Path
    sm: SceneModel
    model: mujoco.MjModel
    data: mujoco.MjData
    n_sub: int  # MuJoCo steps per control tick
    law: ControlLaw
    controller: WholeBodyController
    head: HeadGaze | None  # moves the ideal model's head joints; None: head held
    footsteps: FootstepPlanner  # ExplicitFootsteps, FreeSpaceFootsteps or AStarFootsteps
    unit: PlanningUnit
    step_optimizer: StepOptimizer | None
    planning_budget: PlanningBudget  # what a walking step's search may spend
    sensors: Sensors
    stabilizer: Stabilizer
    monitor: CollisionMonitor
    motion: ObstacleMotion  # moving obstacles: mocap bodies driven to pos + v t
    recorder: object | None  # sim.recording.EpisodeRecorder
    renderer: object | None  # sim.episode_video.EpisodeVideo
    torso: int  # MuJoCo body id of the upper body
    sole_sites: list[int]  # MuJoCo site ids of the left and right sole
    joints: JointRangeMonitor  # MuJoCo's joints against their margined ranges
    torso_z0: float  # the upper body's height at the start [m]
    pushes: list[tuple[float, float, np.ndarray]]  # (start [s], end [s], force (3,) [N])
    time_limit_s: float
    ref: TaskReference  # the task reference, refilled every tick
    initial_state: PatternState  # standing at the start


def set_up_episode(scene: Scene, options: EpisodeOptions) -> EpisodeSetup:
    """The world, the robot's software and the outputs for one episode of `scene`."""
    seed = scene.seed if options.seed is None else options.seed
    rng = np.random.default_rng(seed)
    sm = check_scene(scene)  # a bad scene leaves no output folder behind
    out = _output_folder(Path(options.out_dir))
    model = sm.model
    data = mujoco.MjData(model)
    reset(sm, data)
    n_sub = int(round(CONTROL_PERIOD_S / model.opt.timestep))
    control = replace(options.control, avoidance=options.avoidance and options.control.avoidance)
    pin_model = load_pin_model()
    law = ControlLaw(control, pin_model, collision=CollisionModel(pin_model, scene))
    q0 = mj_to_pin_q(data.qpos)
    law.kinematics(q0)
    feet = _sole_footholds(law)
    masses = mass_model_from_robot(law.model)
    deterministic = options.optimizer is not None and options.optimizer.deterministic
    footsteps = footstep_planner(scene, deterministic, options.clock)
    unit = PlanningUnit(
        footsteps,
        options.walking,
        masses,
        step_time_min_s=scene.step_time_min_s,
        step_time_max_s=scene.step_time_max_s,
        velocity_mps=scene.velocity_mps,
        control_period_s=CONTROL_PERIOD_S,
        clock=options.clock,
    )
    controller = WholeBodyController(
        law, model, q0, CONTROL_PERIOD_S, options.servo_torque_feedforward
    )
    step_optimizer = None
    if options.optimizer is not None:
        predict_law = ControlLaw(control, pin_model, collision=CollisionModel(pin_model, scene))
        step_optimizer = StepOptimizer(
            predict_law, options.walking, masses, options.optimizer, clock=options.clock
        )
    planning_budget = _planning_budget(scene, options, step_optimizer)
    sensors = Sensors(model, rng)
    stabilizer = Stabilizer(options.stabilizer_config, masses, enabled=options.stabilizer)
    monitor = CollisionMonitor(sm)
    recorder, renderer = _outputs(out, sm, options)
    torso = sm.robot_id(mujoco.mjtObj.mjOBJ_BODY, "torso")
    return EpisodeSetup(
        scene=scene,
        options=options,
        seed=seed,
        out_dir=out,
        sm=sm,
        model=model,
        data=data,
        n_sub=n_sub,
        law=law,
        controller=controller,
        head=None if options.head_gaze is None else HeadGaze(options.head_gaze, CONTROL_PERIOD_S),
        footsteps=footsteps,
        unit=unit,
        step_optimizer=step_optimizer,
        planning_budget=planning_budget,
        sensors=sensors,
        stabilizer=stabilizer,
        monitor=monitor,
        motion=ObstacleMotion(sm, data),
        recorder=recorder,
        renderer=renderer,
        torso=torso,
        sole_sites=[sm.robot_id(mujoco.mjtObj.mjOBJ_SITE, f"{f}_sole") for f in ("left", "right")],
        joints=JointRangeMonitor(model),
        torso_z0=float(data.xpos[torso][2]),
        pushes=[
            (p.time_s, p.time_s + p.duration_s, np.asarray(p.force_n, float)) for p in scene.pushes
        ],
        time_limit_s=options.time_limit_s or default_time_limit_s(scene),
        ref=TaskReference.zeros(),
        initial_state=standing_state(0.0, law.com_m.copy(), feet, options.walking),
    )


def _output_folder(out: Path) -> Path:
    """`out`, made if missing; one line (`SimulationError`) if it cannot be."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise SimulationError(f"cannot create the output folder {out}: {err}") from err
    return out


def check_scene(scene: Scene) -> SceneModel:
    """The checks of `scene` that an episode makes before its first tick, beyond the
    parser's (`lola validate` makes the same, without planning or ticks): MuJoCo compiles
    the scene (obstacle names clear of the robot's geoms), with the scene's model error
    applied; explicit footsteps alternate and start with the foot that the first step
    swings (`first_swing_foot` toward the first plan's goal, a command at t = 0 included);
    a course for the A* planner fits its obstacle map (`check_search_area`).

    Returns:
        The compiled scene, the model error applied.

    Raises:
        SceneError: MuJoCo cannot compile the scene.
        PlanningError: The explicit footsteps do not alternate or start with the other
            foot, or the course is larger than the A* planner maps.
    """
    if _plans_with_astar(scene):
        goals = [scene.goal] + [c.goal for c in scene.commands if c.goal is not None]
        check_search_area(scene.start, goals, scene.obstacles)
    sm = compile_scene(scene)
    _apply_model_error(sm.model, scene)
    if scene.footsteps:
        first_goal = CommandQueue(scene).first_goal()
        explicit = ExplicitFootsteps(scene.footsteps, surfaces=scene.obstacles)
        explicit.check_first_swing(first_swing_foot(scene, first_goal))
    return sm


def _sole_footholds(law: ControlLaw) -> dict[str, Foothold]:
    """The feet where the ideal model (after `law.kinematics`) has its sole frames."""
    feet = {}
    for k, foot in enumerate(("left", "right")):
        M = law.data.oMf[law.sole_frames[k]]
        yaw = math.atan2(M.rotation[1, 0], M.rotation[0, 0])
        feet[foot] = Foothold(foot, *M.translation, yaw)
    return feet


def _planning_budget(scene: Scene, options: EpisodeOptions, step_optimizer) -> PlanningBudget:
    """The walking steps' planning budget: the shortest step (or `--budget`) and the
    optimiser's measured integration cost."""
    shortest_step_s = scene.step_time_min_s
    if options.optimizer is not None and options.optimizer.budget_s is not None:
        shortest_step_s = options.optimizer.budget_s
    costs = None if step_optimizer is None else step_optimizer.integration_costs
    return PlanningBudget(options.clock, shortest_step_s, costs)


def footstep_planner(
    scene: Scene, deterministic: bool = False, clock: Callable[[], float] = time.perf_counter
) -> FootstepPlanner:
    """The scene's explicit footsteps if it lists any; else A* among its obstacles (bounded
    by expansions only if `deterministic`, timed by `clock`); else free-space footsteps."""
    if scene.footsteps:
        return ExplicitFootsteps(scene.footsteps, floor_z=0.0, surfaces=scene.obstacles)
    if _plans_with_astar(scene):
        config = AStarConfig(deterministic=deterministic)
        return AStarFootsteps(scene.obstacles, config=config, clock=clock)
    return FreeSpaceFootsteps()


def _plans_with_astar(scene: Scene) -> bool:
    """Whether `footstep_planner` gives the scene the A* planner."""
    return not scene.footsteps and bool(scene.obstacles)


def _outputs(out: Path, sm: SceneModel, options: EpisodeOptions) -> tuple[object, object]:
    """The recorder (its static scene logged) and the video renderer, each None if off."""
    recorder = renderer = None
    if options.record:
        from sim.recording import EpisodeRecorder

        recorder = EpisodeRecorder(out / "recording.rrd", sm)
        recorder.log_static()
    if options.video:
        from sim.episode_video import EpisodeVideo

        renderer = EpisodeVideo(sm.model, *VIDEO_SIZE)
    return recorder, renderer


def _apply_model_error(model: mujoco.MjModel, scene: Scene) -> None:
    """Scale the upper body's mass and inertia by the scene's model error (the simulated
    robot only: the ideal model keeps the MJCF's values)."""
    scale = scene.model_error.upper_body_mass_scale
    if scale == 1.0:
        return
    for name in UPPER_BODY_BODIES:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "lola/" + name)
        model.body_mass[b] *= scale
        model.body_inertia[b] *= scale
    mujoco.mj_setConst(model, mujoco.MjData(model))  # derived masses (subtree, armature)


def first_swing_foot(scene: Scene, goal: Pose2D | None = None) -> str:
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
