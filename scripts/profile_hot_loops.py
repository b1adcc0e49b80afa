"""Where the time of the three hot loops goes: cProfile's top entries of each.

* ``prediction``: one 9 ms prediction of `paper_simulation`'s stepping-over step (the step
  `lola bench` times; its optimised deterministic episode runs first to find it), profiled
  over `--calls` calls after one warm-up;
* ``astar``: the first plan of `paper_experiment` from its start stance (a fresh planner,
  deterministic expansion budget), with the time per expansion;
* ``tick``: the controller ticks of a `flat` episode (6 s, `--no-optimize`), the profiler
  on only inside `WholeBodyController.tick`.

Each section prints the wall time per call without the profiler, then the top `--top`
functions by their own time (cProfile adds about 1 us per Python call, so it inflates code
with many small calls: read the shares, not the absolute times).

Run: ``python scripts/profile_hot_loops.py [--sections prediction astar tick] [--top N]
[--calls N]``.
"""

from __future__ import annotations

import cProfile
import io
import os
import platform
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if __package__ in (None, ""):  # run as `python scripts/profile_hot_loops.py`
    sys.path.insert(0, str(ROOT))

from scripts.arguments import OneLineParser, positive_int, run_script  # noqa: E402

SECTIONS = ("prediction", "astar", "tick")


def _top(profile: cProfile.Profile, top: int) -> str:
    """The `top` entries by own time, paths shortened to the repository's."""
    out = io.StringIO()
    stats = pstats.Stats(profile, stream=out)
    stats.sort_stats("tottime").print_stats(top)
    lines = out.getvalue().replace(str(ROOT) + os.sep, "").splitlines()
    start = next((i for i, line in enumerate(lines) if line.lstrip().startswith("ncalls")), 0)
    return "\n".join(line.rstrip() for line in lines[start:] if line.strip())


def profile_prediction(calls: int, top: int) -> str:
    from scenes import load_scene, resolve_scene
    from scripts.bench import bench_episode, step_problem

    scene = load_scene(resolve_scene("paper_simulation"))
    _, over = bench_episode(scene, log=lambda *_: None)
    prob, _ = step_problem(scene, over, "n3", "fd")
    prob.predict(prob.p0)  # warm-up
    t0 = time.perf_counter()
    for _ in range(calls):
        prob.predict(prob.p0)
    wall_ms = (time.perf_counter() - t0) / calls * 1e3
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(calls):
        prob.predict(prob.p0)
    profile.disable()
    head = f"prediction: paper_simulation step {over.index}, {wall_ms:.1f} ms per call ({calls})"
    return head + "\n" + _top(profile, top)


def profile_astar(top: int) -> str:
    from planner.astar_config import AStarConfig
    from planner.astar_footsteps import AStarFootsteps
    from planner.footstep_plan import FootstepLimits, foothold_at
    from scenes import load_scene, resolve_scene
    from sim.episode_setup import first_swing_foot

    scene = load_scene(resolve_scene("paper_experiment"))
    limits = FootstepLimits()
    lead = first_swing_foot(scene)
    other = "right" if lead == "left" else "left"
    swing = foothold_at(scene.start, lead, limits.nominal_width_m)
    stance = foothold_at(scene.start, other, limits.nominal_width_m)

    def plan():
        planner = AStarFootsteps(scene.obstacles, limits, AStarConfig(deterministic=True))
        result = planner.plan(stance, swing, scene.goal, 10)
        return planner.last_stats, result

    AStarFootsteps(())  # the kernels compile or load first, untimed (planner.kernel_warm_up)
    t0 = time.perf_counter()
    stats, result = plan()
    wall_s = time.perf_counter() - t0
    profile = cProfile.Profile()
    profile.enable()
    plan()
    profile.disable()
    per = wall_s / max(stats.expansions, 1) * 1e6
    head = (
        f"astar: paper_experiment first plan, {wall_s:.2f} s, {stats.expansions} expansions "
        f"({per:.0f} us each), {result.reason}"
    )
    return head + "\n" + _top(profile, top)


def profile_tick(top: int) -> str:
    import numpy as np

    import sim.controller as controller
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    profile = cProfile.Profile()
    tick = controller.WholeBodyController.tick
    profiling = [False]
    times: list[float] = []

    def timed_tick(self, ref):
        if profiling[0]:
            profile.enable()
            out = tick(self, ref)
            profile.disable()
            return out
        t0 = time.perf_counter()
        out = tick(self, ref)
        times.append(time.perf_counter() - t0)
        return out

    scene = load_scene(resolve_scene("flat"))
    controller.WholeBodyController.tick = timed_tick
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for on in (False, True):
                profiling[0] = on
                options = EpisodeOptions(
                    out_dir=Path(tmp) / str(on), progress=False, record=False,
                    optimizer=None, time_limit_s=6.0,
                )  # fmt: skip
                run_episode(scene, options)
    finally:
        controller.WholeBodyController.tick = tick
    head = f"tick: flat, 6 s, median {np.median(times) * 1e6:.1f} us over {len(times)} ticks"
    return head + "\n" + _top(profile, top)


def _main(args) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")  # fmt: skip
    for section in args.sections:
        if section == "prediction":
            text = profile_prediction(args.calls, args.top)
        elif section == "astar":
            text = profile_astar(args.top)
        else:
            text = profile_tick(args.top)
        print("\n" + text, flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="profile_hot_loops", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS), help="what to profile"
    )
    parser.add_argument("--top", type=positive_int, default=12, help="entries each (default 12)")
    parser.add_argument(
        "--calls", type=positive_int, default=5, help="predictions profiled (default 5)"
    )
    return run_script(parser, _main, argv)


if __name__ == "__main__":
    raise SystemExit(main())
