"""How high and how deep can Lola step over? Bars and blocks across the whole way, swept.

    python scripts/step_over_sweep.py [--heights LO:HI] [--depths LO:HI] [--step M]
                                      [--modes heuristic,optimized] [--jobs N] [--out DIR]

Writes one scene per obstacle into DIR/scenes (a box 10 m long across the path, 1.6 m
ahead of the start, goal 3.0 m ahead; bars 0.10 m deep of every height in --heights, blocks
0.07 m high of every depth in --depths, in steps of --step), runs each in each mode with
deterministic budgets (the suite's worker, `scripts/suite.py`), and prints per obstacle and
mode whether it was crossed cleanly: goal reached, no collision, no fall, every executed
step predicted feasible. Then, per sweep and mode, the largest clean value and whether any
value below it failed (`unreachable` or a collision below 0.15 m / 0.25 m is a failure of
the method). DIR/sweep.json keeps every row.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

BAR_DEPTH_M = 0.10
BLOCK_HEIGHT_M = 0.07
OBSTACLE_X_M = 1.6
GOAL_X_M = 3.0


def _range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI in metres, got {text!r}") from None
    if not 0.0 < lo <= hi:
        raise argparse.ArgumentTypeError(f"expected 0 < LO <= HI, got {text!r}")
    return lo, hi


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--heights", type=_range, default=(0.10, 0.22), help="bar heights [m]")
    ap.add_argument("--depths", type=_range, default=(0.10, 0.32), help="block depths [m]")
    ap.add_argument("--step", type=float, default=0.01, help="sweep step [m] (default 0.01)")
    ap.add_argument("--modes", default="heuristic,optimized", help="comma-separated modes")
    ap.add_argument("--jobs", type=int, default=2, help="episodes in parallel (default 2)")
    ap.add_argument("--out", type=Path, default=Path("outputs") / "step_over_sweep")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be a positive integer, got {args.jobs}")
    if not args.step > 0:
        ap.error(f"--step must be > 0 m, got {args.step}")
    return args


def _values(lo: float, hi: float, step: float) -> list[float]:
    n = int(np.floor((hi - lo) / step + 1e-9))
    return [round(lo + k * step, 6) for k in range(n + 1)]


def scene_text(name: str, depth_m: float, height_m: float) -> str:
    """A scene file: a box `depth_m` x 10 m x `height_m` across the path."""
    return f"""# {name}: a box {depth_m:.2f} m deep and {height_m:.2f} m high across the whole way
description = "step-over sweep: {depth_m:.2f} m deep, {height_m:.2f} m high"
seed = 0

[start]
pose = [0.0, 0.0, 0.0]

[goal]
pose = [{GOAL_X_M}, 0.0, 0.0]
velocity = 0.35

[walking]
step_time = [0.7, 1.2]

[[obstacles]]
name = "obstacle"
shape = "box"
size = [{depth_m}, 10.0, {height_m}]
pos = [{OBSTACLE_X_M}, 0.0, {height_m / 2}]
"""


def clean(summary: dict) -> bool:
    """Crossed cleanly: goal, no collision, no fall, every executed step predicted feasible."""
    return (
        bool(summary.get("reached_goal"))
        and not summary.get("collisions")
        and not summary.get("fell")
        and all(s.get("feasible_opt", True) for s in summary.get("steps", []))
    )


def largest_clean(rows: list[dict], key: str) -> tuple[float | None, list[float]]:
    """The largest clean value of `key` and the values below it that failed."""
    ok = [r[key] for r in rows if r["clean"]]
    if not ok:
        return None, sorted(r[key] for r in rows)
    top = max(ok)
    return top, sorted(r[key] for r in rows if not r["clean"] and r[key] < top)


def main(argv: list[str] | None = None) -> int:
    args = _arguments(argv)
    from scripts.suite import MODES, EpisodeJob, run_jobs

    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        print(f"error: unknown mode(s) {bad}; valid modes: {list(MODES)}", file=sys.stderr)
        return 2
    folder = args.out / "scenes"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: cannot write to {args.out}: {exc.strerror}", file=sys.stderr)
        return 2
    cases = [("bar", BAR_DEPTH_M, h) for h in _values(*args.heights, args.step)]
    cases += [("block", d, BLOCK_HEIGHT_M) for d in _values(*args.depths, args.step)]
    jobs, meta = [], []
    for kind, depth, height in cases:
        name = f"{kind}_{depth:.2f}x{height:.2f}".replace(".", "p")
        path = folder / f"{name}.toml"
        path.write_text(scene_text(name, depth, height))
        for mode in modes:
            out = args.out / "episodes" / f"{name}__{mode}"
            jobs.append(EpisodeJob(name, str(path), mode, 0, str(out), deterministic=True))
            meta.append({"kind": kind, "depth_m": depth, "height_m": height, "mode": mode})
    records = run_jobs(jobs, args.jobs, progress=True)
    rows = []
    for m, rec in zip(meta, records, strict=True):
        s = rec.get("summary")
        row = dict(m, clean=bool(s) and clean(s), error=rec.get("error"))
        if s:
            row.update(
                stop_reason=s.get("stop_reason"),
                collisions=len(s.get("collisions", [])),
                fell=s.get("fell"),
                executed_infeasible=sum(
                    1 for st in s.get("steps", []) if st.get("feasible_opt") is False
                ),
            )
        rows.append(row)
        print(
            f"{m['kind']:5s} {m['depth_m']:.2f} x {m['height_m']:.2f} m {m['mode']:9s} "
            f"{'clean' if row['clean'] else 'FAIL '} {row.get('stop_reason')} "
            f"collisions {row.get('collisions')} fell {row.get('fell')} "
            f"executed infeasible {row.get('executed_infeasible')} {row['error'] or ''}"
        )
    result = {"rows": rows, "largest": {}}
    for kind, key in (("bar", "height_m"), ("block", "depth_m")):
        for mode in modes:
            sel = [r for r in rows if r["kind"] == kind and r["mode"] == mode]
            if not sel:
                continue
            top, below = largest_clean(sel, key)
            result["largest"][f"{kind}_{mode}"] = {"largest_clean_m": top, "failed_below": below}
            print(f"{kind} {key[:-2]} {mode}: largest clean {top} m; failed below it: {below}")
    (args.out / "sweep.json").write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
