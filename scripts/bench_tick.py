"""The tick, real-time factor, T_int or A* expansion of two commits, measured in one run here.

`--measure tick` (default) runs the same short episode (default: `flat`, 6 s of sim time,
``--no-optimize --deterministic``) with each commit's own code, checked out into temporary
git worktrees (`scripts.worktrees`), alternating A and B `--repeats` times after one
warm-up pair that is not counted, and prints each pair's `metrics.tick_us_median` (the
median wall time of the episode's controller ticks: the control law's solve and Euler step
and the servo targets; which commit runs first alternates from pair to pair), the median of
each commit over the repeats and their ratio B / A. `--measure rtf` does the same with the
episode's `metrics.real_time_factor` (sim time over wall time, the recording on: issue 14's
real-time factor), `--measure t_int` with `lola bench`'s T_int (each commit's own process
runs paper_simulation's optimised episode, then times 20 predictions of its stepping-over
step after the warm-ups; the pair's line gives each commit's step). `--measure astar` does
the same with `lola bench`'s `astar_expansion_us` (the median A* expansion over the first
plans of `paper_experiment` and three generated courses, `scripts.bench_speed.first_plans`;
the pair's line also gives each commit's first plans [ms]); `--scene` and `--sim-time` apply
to the episode's measures only. The tick's median varies by up to 30 % between episodes on
a 2-core virtual machine, more than between the commits it is meant to compare: alternate,
repeat, and use an otherwise idle machine.

Run: ``python scripts/bench_tick.py --against COMMIT [--commit COMMIT] [--measure
tick|rtf|t_int|astar] [--scene NAME] [--repeats N] [--sim-time S]``. Issue 13's limit on
the tick: ``--against f6558cc`` (the last commit before it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if __package__ in (None, ""):  # run as `python scripts/bench_tick.py`
    sys.path.insert(0, str(ROOT))

from scripts.arguments import OneLineParser, positive_float, positive_int, run_script  # noqa: E402
from scripts.exceptions import UsageError  # noqa: E402
from scripts.worktrees import checked_out, commit_sha  # noqa: E402

#: `--measure`: the episode's metric it reads, and its unit.
EPISODE_METRICS = {"tick": ("tick_us_median", "us"), "rtf": ("real_time_factor", "x")}


def episode_metric(
    tree: Path, scene: str, sim_time_s: float, out: Path, key: str = "tick_us_median"
) -> tuple[float, float]:
    """`metrics[key]` (`tick_us_median` [us] or `real_time_factor`) and the simulated time
    [s] of one episode of the commit checked out in `tree` (the recording on, as `lola run`
    makes it)."""
    command = [sys.executable, "-m", "scripts.cli", "run", scene, "--no-optimize"]
    command += ["--deterministic", "--quiet", "--time-limit", f"{sim_time_s:g}", "--out", str(out)]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONPATH": str(tree)}
    r = subprocess.run(command, cwd=tree, env=env, capture_output=True, text=True)
    summary = out / "summary.json"
    last = (r.stderr.strip().splitlines() or ["no output"])[-1]
    if r.returncode != 0 or not summary.is_file():
        raise UsageError(f"{scene} at {tree.name} failed (exit {r.returncode}): {last}")
    result = json.loads(summary.read_text())
    value = result.get("metrics", {}).get(key)
    if not isinstance(value, int | float):
        raise UsageError(f"{scene} at {tree.name}: no metrics.{key} in {summary}")
    return float(value), float(result.get("sim_time_s", float("nan")))


#: What the first plans' subprocess prints: one JSON line (the bench's figures).
_FIRST_PLANS = (
    "import json; from scripts.bench_speed import first_plans; "
    "plans, us = first_plans(log=lambda *a: None); "
    "print(json.dumps({'expansion_us': us, 'plans': plans}))"
)


#: What the T_int subprocess prints: one JSON line. It uses only what every commit since
#: session 13 has (`bench_episode`, `step_problem`, `WARM_UPS`), as `lola bench` times it:
#: paper_simulation's stepping-over step, the n3 prediction, 20 calls after the warm-ups.
_T_INT = (
    "import json, statistics, time; from scenes import load_scene, resolve_scene; "
    "from scripts.bench import WARM_UPS, bench_episode, step_problem; "
    "scene = load_scene(resolve_scene('paper_simulation')); "
    "_, over = bench_episode(scene, log=lambda *a: None); "
    "prob, _ = step_problem(scene, over, 'n3', 'fd'); "
    "[prob.predict(prob.p0) for _ in range(WARM_UPS)]; ts = []\n"
    "for _ in range(20):\n"
    "    t0 = time.perf_counter(); prob.predict(prob.p0); ts.append(time.perf_counter() - t0)\n"
    "print(json.dumps({'t_int_ms': 1e3 * statistics.median(ts), 'step': over.index}))"
)


def t_int_ms(tree: Path) -> tuple[float, int]:
    """T_int [ms] (`lola bench`'s `t_int_ms`: the median of 20 n3 predictions of
    paper_simulation's stepping-over step) and that step, of the commit checked out in
    `tree`, in its own process."""
    result = _run_json(tree, _T_INT, "T_int")
    return float(result["t_int_ms"]), int(result["step"])


def astar_expansion_us(tree: Path) -> tuple[float, list[float]]:
    """`astar_expansion_us` [us] and the first plans [ms] of the commit checked out in
    `tree` (`scripts.bench_speed.first_plans`, in its own process)."""
    result = _run_json(tree, _FIRST_PLANS, "the first plans")
    return float(result["expansion_us"]), [float(v) for v in result["plans"].values()]


def _run_json(tree: Path, code: str, what: str) -> dict:
    """The JSON line that `code` prints last, run by Python in `tree` with its own code."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    r = subprocess.run([sys.executable, "-c", code], cwd=tree, env=env, capture_output=True,
                       text=True)  # fmt: skip
    if r.returncode != 0:
        err = (r.stderr.strip().splitlines() or ["no output"])[-1]
        raise UsageError(f"{what} at {tree.name} failed (exit {r.returncode}): {err}")
    return json.loads((r.stdout.strip().splitlines() or ["{}"])[-1])


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="bench_tick", description=__doc__.splitlines()[0])
    parser.add_argument("--against", required=True, metavar="COMMIT", help="commit A")
    parser.add_argument("--commit", default="HEAD", help="commit B (default HEAD)")
    parser.add_argument(
        "--measure", choices=("tick", "rtf", "t_int", "astar"), default="tick",
        help="what (default tick)",
    )
    parser.add_argument("--scene", default="flat", help="scene name (default flat)")
    parser.add_argument(
        "--repeats", type=positive_int, default=7, help="episodes per commit (default 7)"
    )
    parser.add_argument(
        "--sim-time", type=positive_float, default=6.0, help="sim seconds (default 6)"
    )
    return parser


def _main(args: argparse.Namespace) -> int:
    shas = [commit_sha(args.against), commit_sha(args.commit)]
    values: list[list[float]] = [[], []]
    unit = "us"
    digits = 3 if args.measure == "rtf" else 1
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    episode = args.measure in EPISODE_METRICS
    if episode:
        key, unit = EPISODE_METRICS[args.measure]
        print(f"scene {args.scene}, {args.sim_time:g} sim s, --no-optimize --deterministic")
        print(f"A {shas[0][:8]}  B {shas[1][:8]}: metrics.{key} [{unit}] per pair")
    elif args.measure == "t_int":
        unit, digits = "ms", 2
        print("T_int of paper_simulation's stepping-over step (lola bench's t_int_ms)")
        print(f"A {shas[0][:8]}  B {shas[1][:8]}: median of 20 predictions [ms] per pair")
    else:
        print("first plans of paper_experiment and three generated courses (lola bench)")
        print(f"A {shas[0][:8]}  B {shas[1][:8]}: median A* expansion [us] per pair")
    with checked_out(shas, prefix="bench_tick_") as trees, tempfile.TemporaryDirectory() as tmp:
        for r in range(-1, args.repeats):  # r = -1: the warm-up pair
            order = (0, 1) if r % 2 == 0 else (1, 0)  # who runs first alternates
            pair, extra = [0.0, 0.0], ["", ""]
            for k in order:
                if episode:
                    out = Path(tmp) / f"{k}_{r}"
                    pair[k], sim_s = episode_metric(trees[k], args.scene, args.sim_time, out, key)
                    extra[k] = f"{sim_s:.2f}"
                elif args.measure == "t_int":
                    pair[k], step = t_int_ms(trees[k])
                    extra[k] = str(step)
                else:
                    pair[k], plans = astar_expansion_us(trees[k])
                    extra[k] = ", ".join(f"{v:.0f}" for v in plans)
            if r >= 0:
                for k in (0, 1):
                    values[k].append(pair[k])
                if episode:
                    shown = f"sim {extra[0]} / {extra[1]} s"
                elif args.measure == "t_int":
                    shown = f"step {extra[0]} / {extra[1]}"
                else:
                    shown = f"first plans A {extra[0]} ms, B {extra[1]} ms"
                print(f"  {r + 1:2d}  A {pair[0]:7.{digits}f}  B {pair[1]:7.{digits}f}  ({shown})",
                      flush=True)  # fmt: skip
    a, b = statistics.median(values[0]), statistics.median(values[1])
    print(
        f"median over {args.repeats}: A {a:.{digits}f} {unit}, B {b:.{digits}f} {unit}, "
        f"ratio B / A {b / a:.3f}"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_script(_parser(), _main, argv)


if __name__ == "__main__":
    raise SystemExit(main())
