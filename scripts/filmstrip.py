"""A filmstrip of a step over an obstacle: frames of the episode's video side by side.

    python scripts/filmstrip.py [SCENE] [--step N] [--frames 6] [--out DIR]

Runs SCENE (default paper_simulation) optimised with deterministic budgets and a video
(headless, `MUJOCO_GL=egl`), picks step N (default: the step whose chosen swing pitch is the
largest, the trailing foot of the step-over), and writes DIR/filmstrip.png: `--frames`
frames evenly over that step, from the double support (the rear heel rising in toe-off)
through the swing (the trailing foot pitched toe down) to touch-down, each cropped to the
legs and labelled with its time, the swing pitch and the toe angle of the plan. The
episode's summary.json and video.mp4 stay in DIR (default outputs/filmstrip/<scene>).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", default="paper_simulation", help="scene file or name")
    ap.add_argument("--step", type=int, default=None, help="step index (default: see above)")
    ap.add_argument("--frames", type=int, default=6, help="frames in the strip (default 6)")
    ap.add_argument("--out", type=Path, default=None, help="output folder")
    args = ap.parse_args(argv)
    if not 2 <= args.frames <= 12:
        ap.error(f"--frames must be between 2 and 12, got {args.frames}")
    return args


def chosen_step(summary: dict, step: int | None) -> int | str:
    """The step to show (module docstring), or a one-line problem."""
    steps = {s["index"]: s for s in summary["steps"]}
    if step is not None:
        return step if step in steps else f"no step {step}; steps: 0..{max(steps, default=-1)}"
    pitched = [s for s in summary["steps"] if s.get("params_opt", {}).get("pitch", 0.0) > 0.0]
    if not pitched:
        return "no step of this episode pitches its swing foot (no step over an obstacle)"
    return max(pitched, key=lambda s: s["params_opt"]["pitch"])["index"]


def _label(image: np.ndarray, text: str) -> np.ndarray:
    """The frame with `text` written into its top-left corner (matplotlib, headless)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h, w = image.shape[:2]
    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.axis("off")
    ax.text(8, 22, text, color="white", fontsize=11, bbox={"facecolor": "black", "alpha": 0.6})
    fig.canvas.draw()
    out = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    args = _arguments(argv)
    import imageio.v2 as iio2
    import imageio.v3 as iio

    from optimizer.step_optimizer import StepOptimizerConfig
    from scripts.arguments import scene_or_report
    from sim.episode import EpisodeOptions, run_episode
    from sim.episode_setup import VIDEO_FPS

    scene = scene_or_report(args.scene)
    if scene is None:
        return 2
    out = args.out or Path("outputs") / "filmstrip" / scene.name
    print(f"running {scene.name} (optimised, deterministic, video) ...", flush=True)
    result = run_episode(
        scene,
        EpisodeOptions(
            out_dir=out,
            video=True,
            record=False,
            progress=False,
            optimizer=StepOptimizerConfig(deterministic=True),
        ),
    )
    index = chosen_step(result.summary, args.step)
    if isinstance(index, str):
        print(f"error: {index}", file=sys.stderr)
        return 2
    detail = next(d for d in result.step_details if d.index == index)
    t0, t1 = float(detail.t_s[0]), float(detail.t_s[-1])
    pattern = detail.pattern_opt  # the executed (chosen) set's pattern
    reader = iio2.get_reader(result.files["video"])  # the ffmpeg plugin imageio ships
    times = np.linspace(t0, t1, args.frames)
    k = FEET_INDEX[detail.swing_foot]
    tiles = []
    for t in times:
        frame = reader.get_data(int(round(t * VIDEO_FPS)))
        h, w = frame.shape[:2]
        crop = frame[int(0.45 * h) : int(0.97 * h), int(0.2 * w) : int(0.85 * w)]  # the legs
        text = f"t = {t - t0:.2f} s"
        if pattern is not None:
            s = pattern.sample(np.array([t]))
            text += (
                f", pitch {math.degrees(float(s.foot_pitch_rad[0, k])):.0f} deg, "
                f"toe {math.degrees(float(s.toe_rad[0, k])):.0f} deg"
            )
        tiles.append(_label(crop, text))
    strip = np.concatenate(tiles, axis=1)
    path = out / "filmstrip.png"
    iio.imwrite(path, strip)
    print(f"{scene.name} step {index} ({detail.swing_foot} foot): {path}")
    return 0


FEET_INDEX = {"left": 0, "right": 1}

if __name__ == "__main__":
    raise SystemExit(main())
