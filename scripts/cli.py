"""The `lola` command line.

Bad input (a malformed scene, an unknown camera, a value out of range) is answered with one
line on stderr naming the problem and the valid alternatives, and exit code 2: argparse's
own errors, and any of the project's errors (`scenes.exceptions.LolaError`: scene,
planning, usage problems) that a command raises; other exceptions are bugs and keep their
traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from scenes.exceptions import LolaError  # noqa: E402
from scripts.arguments import (  # noqa: E402
    OneLineParser,
    non_negative_int,
    positive_float,
    positive_int,
    writable_folder,
)
from scripts.bench import add_bench_parser  # noqa: E402
from scripts.exceptions import UsageError  # noqa: E402
from scripts.generate import add_generate_parser  # noqa: E402
from scripts.report import add_report_parser  # noqa: E402
from scripts.suite import add_suite_parser  # noqa: E402
from scripts.validate import add_validate_parser  # noqa: E402
from scripts.view import add_view_parser  # noqa: E402


def cmd_list(args: argparse.Namespace) -> int:
    from scenes import list_scenes, load_scene

    for path in list_scenes():
        scene = load_scene(path)
        n = len(scene.obstacles)
        noun = "obstacle " if n == 1 else "obstacles"
        print(f"{path.stem:24s} {n:2d} {noun}  {scene.description}")
    return 0


def check_image_size(model, width: int, height: int) -> None:
    """Raise UsageError unless a `width` x `height` [px] image fits the scene's offscreen
    buffer (the compiled MuJoCo `model`'s ``vis.global_.offwidth`` x ``offheight``)."""
    max_w, max_h = model.vis.global_.offwidth, model.vis.global_.offheight
    if not (0 < width <= max_w and 0 < height <= max_h):
        raise UsageError(
            f"image size {width}x{height} is outside 1x1 .. {max_w}x{max_h} "
            "(the scene's offscreen buffer)"
        )


def cmd_show(args: argparse.Namespace) -> int:
    from scenes import load_scene, resolve_scene
    from sim.episode_setup import check_scene
    from sim.render import save_png
    from sim.scene_picture import scene_picture

    scene = load_scene(resolve_scene(args.scene))
    out = Path(args.out) if args.out else Path("outputs") / f"{scene.name}.png"
    if out.suffix.lower() != ".png":
        raise UsageError(f"--out must name a .png file, got '{out}'")
    writable_folder(out.parent)
    sm = check_scene(scene)  # lola run's checks, before its planner maps the course
    check_image_size(sm.model, args.width, args.height)
    picture = scene_picture(sm, args.camera, args.width, args.height, plan=not args.no_plan)
    save_png(picture.image, out)
    plan = picture.plan
    planned = "no plan" if plan is None else (
        f"{len(plan.footholds)} planned footsteps ({plan.reason}, {picture.plan_time_s:.2f} s)"
    )
    print(
        f"wrote {out} ({args.width}x{args.height}, camera '{args.camera}', scene "
        f"'{scene.name}', {planned})"
    )
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeInterrupted, EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(args.scene))
    if args.seed is not None:
        scene = replace(scene, seed=args.seed)
    out = writable_folder(Path(args.out) if args.out else Path("outputs") / scene.name)
    from optimizer.step_optimizer import StepOptimizerConfig
    from scripts.kernel_cache import uncompiled_modules

    if not args.quiet and uncompiled_modules():
        print("compiling the numba kernels (the first run after an install or an update, "
              "about a minute; later runs load them)", file=sys.stderr, flush=True)  # fmt: skip

    optimizer = StepOptimizerConfig(
        optimize=not args.no_optimize,
        parameterization=args.params,
        budget_s=args.budget,
        deterministic=args.deterministic,
        gradient=args.gradient,
    )
    options = EpisodeOptions(
        out_dir=out,
        seed=args.seed,
        video=args.video,
        stabilizer=not args.no_stabilizer,
        avoidance=not args.no_avoidance,
        time_limit_s=args.time_limit,
        progress=not args.quiet,
        optimizer=optimizer,
    )
    try:
        result = run_episode(scene, options)
    except EpisodeInterrupted as stop:
        s = stop.result.summary
        print(f"lola: {s['stop_message']}: {stop.result.files['summary']}", file=sys.stderr)
        return INTERRUPTED_EXIT
    s = result.summary
    m = s["metrics"]
    print(
        f"{s['scene']}: stop_reason={s['stop_reason']} reached_goal={s['reached_goal']} "
        f"fell={s['fell']} collisions={len(s['collisions'])} steps={len(s['steps'])} "
        f"sim_time={s['sim_time_s']:.2f}s wall_time={s['wall_time_s']:.1f}s "
        f"rtf={m['real_time_factor']:.2f} tick={m['tick_us_median']}us "
        f"com_rms={m['com_rms_error_m']} foothold_err_mean={m['foothold_error_m_mean']}"
    )
    if s.get("stop_message"):
        print(f"  {s['stop_message']}")
    for name, path in result.files.items():
        print(f"  {name}: {path}")
    print(run_verdict(s))
    if args.check and not result.ok:
        return 1
    return 0


def run_verdict(summary: dict) -> str:
    """`lola run`'s last line: how the episode ended, and the steps executed with an
    infeasible predicted set (and why) or rejected as infeasible."""
    steps = len(summary["steps"])
    if summary["reached_goal"]:
        head = f"goal reached in {steps} steps"
    else:
        why = summary["stop_message"] or summary["stop_reason"]
        head = f"goal not reached: {summary['stop_reason']} after {steps} steps ({why})"
    bad = summary["metrics"].get("executed_infeasible_steps", [])
    if bad:
        which = ", ".join(f"step {b['index']} ({b['reason'] or 'infeasible'})" for b in bad)
        head += f"; {len(bad)} executed with an infeasible predicted set: {which}"
    else:
        head += "; none executed with an infeasible predicted set"
    rejected = summary.get("rejected_steps", [])
    if rejected:
        head += f"; {len(rejected)} rejected as infeasible (the robot stopped instead)"
    return head


def add_show_parser(sub) -> None:
    """Add `lola show` to the `lola` sub-command parsers."""
    p = sub.add_parser(
        "show", help="render a scene offscreen to a PNG, with the goal and the footstep plan"
    )
    p.add_argument("scene", metavar="SCENE", help="a scene file, or a scene name from scenes/")
    p.add_argument("--out", help="the PNG to write (default: outputs/<scene name>.png)")
    p.add_argument(
        "--no-plan",
        action="store_true",
        help="draw the goal only: no footstep planning (A* can take a second)",
    )
    p.add_argument(
        "--camera",
        default="free",
        help="'free' (an overview of the scene, default), 'track' (follows the robot) or "
        "'head_camera' (the robot's RGB-D camera)",
    )
    p.add_argument("--width", type=positive_int, default=1280, help="image width [px]")
    p.add_argument("--height", type=positive_int, default=720, help="image height [px]")
    p.set_defaults(func=cmd_show)


def add_run_parser(sub) -> None:
    """Add `lola run` to the `lola` sub-command parsers."""
    p = sub.add_parser("run", help="run an episode: plan and walk the scene in MuJoCo")
    p.add_argument("scene", metavar="SCENE", help="a scene file, or a scene name from scenes/")
    p.add_argument("--out", help="output folder (default: outputs/<scene name>/)")
    p.add_argument("--seed", type=non_negative_int, help="overrides the scene's seed")
    p.add_argument("--video", action="store_true", help="write video.mp4 (tracking camera)")
    p.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if the robot fell, collided, missed the expected outcome (the goal, or "
        "the unreachable stop of an expect = \"unreachable\" scene) or moved a MuJoCo joint "
        "more than 1 degree past its margined range"
    )
    p.add_argument("--no-stabilizer", action="store_true", help="switch the stabiliser off")
    p.add_argument(
        "--no-avoidance",
        action="store_true",
        help="switch the swing leg's environment collision avoidance off",
    )
    p.add_argument(
        "--time-limit",
        type=positive_float,
        metavar="SECONDS",
        help="sim-time limit [s] (default: from the distance to the goal)",
    )
    p.add_argument(
        "--no-optimize",
        action="store_true",
        help="heuristic baseline: predict the planner's parameters, do not repair or optimise them",
    )
    p.add_argument(
        "--params",
        choices=["n3", "n7"],
        default="n3",
        help="optimised parameter set (default n3: dz, dy, H)",
    )
    p.add_argument(
        "--gradient",
        choices=["fd", "analytic"],
        default="fd",
        help="gradient of the cost: forward differences (default, the faster one measured "
        "for n3) or the analytic sensitivities of eq. (15)",
    )
    p.add_argument(
        "--budget",
        type=positive_float,
        metavar="SECONDS",
        help="planning budget per step [s] (default: the step's time)",
    )
    p.add_argument(
        "--deterministic",
        action="store_true",
        help="budgets counted in integrations/expansions, not time: the same "
        "input gives the same result on any machine",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)


def _version() -> str:
    """The installed package's version (pyproject.toml's)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lola")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="lola",
        description="Lola walks obstacle courses in MuJoCo with predictive kinematic "
        "evaluation and optimisation of every step (Hildebrandt et al. 2016).",
    )
    parser.add_argument("--version", action="version", version=f"lola {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser("list", help="one line per scene in scenes/")
    p.set_defaults(func=cmd_list)
    add_show_parser(sub)
    add_run_parser(sub)
    add_report_parser(sub)
    add_bench_parser(sub)
    add_suite_parser(sub)
    add_generate_parser(sub)
    add_view_parser(sub)
    add_validate_parser(sub)
    return parser


#: Exit code after the reader of stdout went away (`lola list | head`): 128 + SIGPIPE, what
#: the shell reports for a program that a closed pipe ends.
CLOSED_PIPE_EXIT = 141
#: Exit code of a run the user ended (Ctrl-C): 128 + SIGINT, as the shell reports it.
INTERRUPTED_EXIT = 130


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)  # --help writes to stdout too
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's last flush
        return code
    except LolaError as err:
        print(f"lola: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lola: interrupted (Ctrl-C)", file=sys.stderr)
        return INTERRUPTED_EXIT
    except BrokenPipeError:
        # The reader closed the pipe: stop quietly. Point stdout at /dev/null so that the
        # interpreter's final flush does not raise (and print) the same error again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return CLOSED_PIPE_EXIT


if __name__ == "__main__":
    sys.exit(main())
