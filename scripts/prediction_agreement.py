"""Is the 9 ms prediction a faithful proxy? Every step predicted at 9 ms and at 1.5 ms.

    python scripts/prediction_agreement.py [SCENE ...] [--jobs N] [--json FILE]

Runs each scene's heuristic episode (``--no-optimize``, deterministic budgets; default: all
shipped scenes) and predicts every planned step, from the planned state the episode
started it from, twice: at the prediction's step (6 control periods, 9 ms) and at the
controller's (1.5 ms). The steps are counted apart by whether the robot passes within
0.3 m of an obstacle (the 1.5 ms rollout's configurations, every 9 ms, against the scene's
obstacles). Per group it prints how many verdicts agree and how many costs V agree within
10 %; per disagreeing step, both verdicts and costs.

The acceptance (``tests/test_prediction_agreement.py``): near obstacles all verdicts but one
agree and every V within 10 %; elsewhere at least 95 % of the steps agree in both.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

#: A step "passes near an obstacle" when the robot comes this close to one [m].
NEAR_M = 0.3
#: Costs agree when they differ by at most this fraction of the 1.5 ms cost.
V_RTOL = 0.10


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenes", nargs="*", help="scene files or names (default: all shipped)")
    ap.add_argument("--jobs", type=int, default=1, help="episodes in parallel (default 1)")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows to this file")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be a positive integer, got {args.jobs}")
    return args


def scene_rows(scene_ref: str) -> list[dict]:
    """One row per planned step of the scene's heuristic episode (module docstring)."""
    import pinocchio as pin

    from optimizer.prediction import PredictionConfig, Predictor
    from optimizer.step_optimizer import StepOptimizerConfig
    from robot.collision_model import CollisionModel
    from robot.control_law import ControlConfig, ControlLaw
    from robot.kinematics import load_pin_model
    from robot.model import CONTROL_PERIOD_S
    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    scene = load_scene(resolve_scene(scene_ref))
    with tempfile.TemporaryDirectory() as out:
        result = run_episode(
            scene,
            EpisodeOptions(
                out_dir=Path(out),
                progress=False,
                record=False,
                optimizer=StepOptimizerConfig(optimize=False, deterministic=True),
            ),
        )
    model = load_pin_model()

    def predictor(dt_s: float) -> Predictor:
        law = ControlLaw(ControlConfig(), model, collision=CollisionModel(model, scene))
        return Predictor(law, PredictionConfig(dt_s=dt_s))

    coarse, fine = predictor(PredictionConfig().dt_s), predictor(CONTROL_PERIOD_S)
    near_model = CollisionModel(model, scene)
    env_pairs = near_model.pair_mask("env") | near_model.pair_mask("body")
    data = model.createData()
    rows = []
    for d in result.step_details:
        if d.plan is None or d.plan.is_stop:
            continue
        a = coarse.predict(d.q_start, d.plan.pattern)
        b = fine.predict(d.q_start, d.plan.pattern)
        closest = np.inf
        if env_pairs.any():
            for q in b.q[::6]:
                pin.forwardKinematics(model, data, q)
                res = near_model.compute(q, data, active_distance_m=NEAR_M, pairs=env_pairs)
                closest = min(closest, res.min_distance_m["env"])
        rows.append(
            {
                "scene": scene.name,
                "step": d.index,
                "near": bool(closest < NEAR_M),
                "closest_m": float(closest),
                "verdict_9ms": a.reason,
                "verdict_1p5ms": b.reason,
                "V_9ms": a.cost,
                "V_1p5ms": b.cost,
            }
        )
    return rows


def agrees(row: dict) -> tuple[bool, bool]:
    """(verdicts agree, V agrees within V_RTOL) of one row."""
    same = row["verdict_9ms"] == row["verdict_1p5ms"]
    close = abs(row["V_9ms"] - row["V_1p5ms"]) <= V_RTOL * abs(row["V_1p5ms"])
    return same, close


def summarise(rows: list[dict]) -> dict:
    """Per group ("near", "far"): steps, verdicts agreeing, V agreeing."""
    out = {}
    for group, near in (("near", True), ("far", False)):
        sel = [r for r in rows if r["near"] == near]
        flags = [agrees(r) for r in sel]
        out[group] = {
            "steps": len(sel),
            "verdicts_agree": sum(f[0] for f in flags),
            "V_agree": sum(f[1] for f in flags),
            "both_agree": sum(f[0] and f[1] for f in flags),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    args = _arguments(argv)
    from scenes import resolve_scene
    from scenes.exceptions import LolaError
    from scenes.scene_file import list_scenes

    names = args.scenes or [p.stem for p in list_scenes()]
    try:
        for name in names:
            resolve_scene(name)
    except (LolaError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for name, scene_rows_ in zip(names, pool.map(scene_rows, names), strict=True):
            print(f"{name}: {len(scene_rows_)} steps", flush=True)
            rows += scene_rows_
    for r in rows:
        same, close = agrees(r)
        if not (same and close):
            print(
                f"  {r['scene']} step {r['step']} ({'near' if r['near'] else 'far'}, "
                f"closest {r['closest_m']:.3f} m): 9 ms {r['verdict_9ms']} V {r['V_9ms']:.2f}, "
                f"1.5 ms {r['verdict_1p5ms']} V {r['V_1p5ms']:.2f}"
            )
    summary = summarise(rows)
    for group, s in summary.items():
        print(
            f"{group}: {s['steps']} steps, verdicts agree {s['verdicts_agree']}, V within "
            f"{V_RTOL:.0%} {s['V_agree']}, both {s['both_agree']}"
        )
    if args.json is not None:
        args.json.write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
