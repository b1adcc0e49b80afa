"""What the servos' torque feed-forward costs the controller tick, and what it buys.

Runs the same short episode (default: `flat`, 6 s of sim time, no prediction, no recording)
with and without `EpisodeOptions.servo_torque_feedforward`, alternating, `--repeats` times
each after one discarded warm-up pair, and prints per setting the median of the episodes'
`metrics.tick_us_median` (the controller tick's median wall time), their ratio from the
same run, and the episode's mean and largest touch-down distance from the planned foothold
(deterministic: the same every repeat). The tick's wall time varies by 30 % between
episodes on a 2-core machine, so use several repeats on an otherwise idle machine.

Run: `python scripts/bench_servo_feedforward.py [--scene NAME] [--repeats N]`
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
from pathlib import Path

from scripts.arguments import scene_or_report
from sim.episode import EpisodeOptions, run_episode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="flat", help="scene (default flat)")
    parser.add_argument("--repeats", type=int, default=3, help="episodes per setting (default 3)")
    parser.add_argument("--sim-time", type=float, default=6.0, help="sim seconds (default 6)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.sim_time <= 0:
        parser.error("--repeats must be >= 1 and --sim-time > 0")
    scene = scene_or_report(args.scene)
    ticks: dict[bool, list[float]] = {True: [], False: []}
    landing: dict[bool, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(-1, args.repeats):  # r = -1: the warm-up pair, not counted
            for torque in (True, False):
                options = EpisodeOptions(
                    out_dir=Path(tmp) / f"{torque}_{r}",
                    progress=False,
                    record=False,
                    optimizer=None,
                    time_limit_s=args.sim_time,
                    servo_torque_feedforward=torque,
                )
                m = run_episode(scene, options).summary["metrics"]
                if r < 0:
                    continue
                ticks[torque].append(m["tick_us_median"])
                landing[torque] = (m["foothold_error_m_mean"], m["foothold_error_m_max"])
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"scene {scene.name}, {args.sim_time:g} sim s, {args.repeats} episodes per setting")
    for torque, label in ((True, "with torque feed-forward"), (False, "velocity only")):
        mean, worst = landing[torque]
        print(
            f"{label:26s} tick median {statistics.median(ticks[torque]):7.1f} us; "
            f"touch-down error mean {mean * 100:.2f} cm, max {worst * 100:.2f} cm"
        )
    ratio = statistics.median(ticks[True]) / statistics.median(ticks[False])
    print(f"tick ratio (with / without) {ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
