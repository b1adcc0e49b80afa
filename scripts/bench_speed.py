"""`lola bench`'s speed figures beyond the prediction: A* expansions, first plans and
real-time factors (issue 14's `astar_expansion_us`, `first_plan_ms`, `rtf`).

- First plans: the A* planner's first plan from the standing start, as the episode makes it
  (a fresh planner, the scene's first swing foot, its real-time limits), on
  `paper_experiment` and on :data:`GENERATED` courses of `lola generate` (made in memory,
  seed :data:`GENERATED_SEED`). The A* reads its clock once per expansion (its time check),
  so a clock that notes every read gives each expansion's wall time without touching the
  search: `astar_expansion_us` is their median over all of these plans. The planner's
  numba kernels compile (or load from their cache) when the first planner is made, before
  any timed plan (`planner.kernel_warm_up`).
- Real-time factors: `metrics.real_time_factor` of `lola run SCENE --no-optimize
  --deterministic --quiet` (the recording on) for `flat` and `paper_experiment`.
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import numpy as np

from scripts.exceptions import UsageError

#: The generated courses timed: (difficulty, index) of `lola generate --seed GENERATED_SEED`.
GENERATED = (("medium", 0), ("hard", 0), ("hard", 1))
GENERATED_SEED = 2026
#: The scenes of the real-time factors, by `rtf` key.
RTF_SCENES = {"flat_heuristic": "flat", "paper_experiment_heuristic": "paper_experiment"}


class ReadTimes:
    """A clock (`time.perf_counter`) that keeps the time of every read."""

    def __init__(self) -> None:
        self.reads: list[float] = []

    def __call__(self) -> float:
        t = time.perf_counter()
        self.reads.append(t)
        return t


def first_plan(scene) -> tuple[float, list[float], str]:
    """(wall time [s], each expansion's wall time [s], reason) of the A* planner's first plan
    of `scene` from its standing start, as the episode plans it."""
    from planner.astar_footsteps import AStarConfig, AStarFootsteps
    from planner.footstep_plan import FootstepLimits, foothold_at
    from sim.episode_setup import first_swing_foot

    limits = FootstepLimits()
    lead = first_swing_foot(scene)
    other = "right" if lead == "left" else "left"
    swing = foothold_at(scene.start, lead, limits.nominal_width_m)
    stance = foothold_at(scene.start, other, limits.nominal_width_m)
    clock = ReadTimes()
    planner = AStarFootsteps(scene.obstacles, limits, AStarConfig(), clock=clock)
    t0 = time.perf_counter()
    # the search runs to the goal whatever the horizon (stop_at_horizon is off); a long one
    # keeps the plan whole, so that its reason says whether it reached the goal
    assert not planner.config.stop_at_horizon
    plan = planner.plan(stance, swing, scene.goal, 10_000)
    wall_s = time.perf_counter() - t0
    # reads: the plan's start, one time check before each expansion, (when the time limit
    # ends the search) the check that fails, the plan's end; an expansion lasts from its
    # check to the next read
    expansions = planner.last_stats.expansions
    if len(clock.reads) not in (expansions + 2, expansions + 3):
        raise UsageError(f"{scene.name}: {len(clock.reads)} clock reads for {expansions} "
                         "expansions; the A* search's time check has moved")  # fmt: skip
    return wall_s, np.diff(clock.reads[1 : expansions + 2]).tolist(), plan.reason


def generated_scenes() -> list:
    """The :data:`GENERATED` courses, parsed from `lola generate`'s text."""
    from scenes import parse_scene
    from scripts.generate import generate_scene_text, scene_name

    scenes = []
    for difficulty, index in GENERATED:
        text, _, _ = generate_scene_text(difficulty, GENERATED_SEED, index)
        name = scene_name(difficulty, GENERATED_SEED, index)
        scenes.append(parse_scene(tomllib.loads(text), source=name, folder=Path(".")))
    return scenes


def first_plans(log=print) -> tuple[dict, float]:
    """({scene name: first plan [ms]}, median expansion [us]) over paper_experiment and the
    generated courses."""
    from scenes import load_scene, resolve_scene

    scenes = [load_scene(resolve_scene("paper_experiment")), *generated_scenes()]
    plans, expansions = {}, []
    for scene in scenes:
        wall_s, each, reason = first_plan(scene)
        plans[scene.name] = 1e3 * wall_s
        expansions += each
        log(f"first plan of {scene.name}: {1e3 * wall_s:.0f} ms, {len(each)} expansions, "
            f"{reason}")  # fmt: skip
    return plans, 1e6 * float(np.median(expansions))


#: Episodes per scene of the real-time factor, whose median it reports: one episode's factor
#: varies by 10-20 % on a 2-core virtual machine.
RTF_RUNS = 3


def real_time_factors(log=print, runs: int = RTF_RUNS, run=None) -> dict:
    """{`rtf` key: real-time factor} of the :data:`RTF_SCENES` (heuristic, deterministic,
    the recording on), each the median of `runs` episodes in a temporary folder (`run`:
    scene name, folder -> summary, for tests)."""
    import tempfile

    run = run or _heuristic_episode
    out = {}
    with tempfile.TemporaryDirectory(prefix="lola_bench_rtf_") as tmp:
        for key, name in RTF_SCENES.items():
            factors = [
                run(name, Path(tmp) / f"{name}_{k}")["metrics"]["real_time_factor"]
                for k in range(runs)
            ]
            out[key] = float(np.median(factors))
            shown = ", ".join(f"{f:.2f}" for f in factors)
            log(f"{name} --no-optimize --deterministic: real-time factor {out[key]:.2f} "
                f"(median of {shown})")  # fmt: skip
    return out


def _heuristic_episode(name: str, out_dir: Path) -> dict:
    """summary.json of `lola run NAME --no-optimize --deterministic --quiet --out out_dir`."""
    from optimizer.step_optimizer import StepOptimizerConfig
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    options = EpisodeOptions(
        out_dir=out_dir,
        progress=False,
        optimizer=StepOptimizerConfig(optimize=False, deterministic=True),
    )
    return run_episode(load_scene(resolve_scene(name)), options).summary


__all__ = ["first_plan", "first_plans", "generated_scenes", "real_time_factors"]
