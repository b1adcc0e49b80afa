"""The episode's video: its frames carry the plan and a caption that follows the steps, and
making it changes nothing that the episode measures."""

from __future__ import annotations

import re
from types import SimpleNamespace

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest
from test_determinism import strip_wall_clock

from optimizer.step_optimizer import StepOptimizerConfig
from planner.footstep_plan import Foothold
from scenes import Pose2D, load_scene, resolve_scene
from sim.episode import EpisodeOptions, run_episode
from sim.episode_setup import VIDEO_FPS, VIDEO_SIZE
from sim.episode_video import EpisodeVideo
from sim.render import SceneRenderer
from sim.scene_builder import compile_scene, reset
from sim.video_caption import step_verdict

SIM_S = 3.0
CAPTION = re.compile(r"t +(\d+\.\d\d) s   step (\S+)   (.+)")


def test_a_frame_is_the_decorated_picture_with_the_caption_on_top():
    sm = compile_scene(load_scene(resolve_scene("flat")))
    data = mujoco.MjData(sm.model)
    reset(sm, data)
    data.time = 1.25
    video = EpisodeVideo(sm.model, *VIDEO_SIZE)
    foothold = Foothold("left", 0.3, 0.1, 0.0, 0.0)
    plan = SimpleNamespace(is_stop=False, footsteps=SimpleNamespace(reason="horizon"))
    pattern = SimpleNamespace(steps=(SimpleNamespace(foothold=foothold),))
    video.start_step(plan, pattern, Pose2D(4.0, 0.0, 0.0), [{"index": 5, "feasible_opt": False}])
    assert video.caption(data.time) == "t   1.25 s   step 5   infeasible"
    assert video.decorations.footholds == (foothold,) and video.decorations.goal.x == 4.0
    frame = video.render(data)
    video.close()
    renderer = SceneRenderer(sm.model, *VIDEO_SIZE)
    bare = renderer.render(data, decorations=video.decorations)
    renderer.close()
    differ = (frame != bare).any(axis=2)
    assert differ[:40, :300].sum() > 1000, "the caption in the top-left corner"
    assert not differ[60:].any() and not differ[:, 400:].any(), "the rest is the picture"


@pytest.fixture(scope="module")
def flat_runs(tmp_path_factory):
    """3 s of flat with the heuristic prediction, with the video (its captions kept) and
    without."""
    scene = load_scene(resolve_scene("flat"))
    captions: list[str] = []
    caption = EpisodeVideo.caption

    def keep(self, t_s):
        captions.append(caption(self, t_s))
        return captions[-1]

    runs = {}
    for video in (True, False):
        out = tmp_path_factory.mktemp(f"video_{video}")
        options = EpisodeOptions(
            out_dir=out,
            video=video,
            record=False,
            progress=False,
            time_limit_s=SIM_S,
            optimizer=StepOptimizerConfig(optimize=False, deterministic=True),
        )
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(EpisodeVideo, "caption", keep)
            runs[video] = run_episode(scene, options)
    return runs, captions


@pytest.mark.episode
def test_the_video_changes_nothing_the_episode_measures(flat_runs):
    runs, _ = flat_runs
    assert "video" in runs[True].files and "video" not in runs[False].files
    assert len(runs[True].summary["steps"]) >= 3
    assert strip_wall_clock(runs[True].summary) == strip_wall_clock(runs[False].summary)


@pytest.mark.episode
def test_the_captions_follow_the_steps(flat_runs):
    runs, captions = flat_runs
    steps = runs[True].summary["steps"]
    frames = iio.imread(runs[True].files["video"])
    assert len(captions) == len(frames) == round(SIM_S * VIDEO_FPS) + 1
    parsed = [CAPTION.fullmatch(c).groups() for c in captions]
    times = [float(t) for t, _, _ in parsed]
    # a frame at the first tick (1.5 ms) from each 1 / VIDEO_FPS; the caption rounds to 10 ms
    np.testing.assert_allclose(times, np.arange(len(times)) / VIDEO_FPS, atol=0.0015 + 0.005)
    indices = [int(k) for _, k, _ in parsed]
    assert indices == sorted(indices) and set(indices) == {s["index"] for s in steps}
    for _, k, verdict in parsed:
        assert verdict == step_verdict(steps[int(k)]) == "feasible"
    # the caption's box is in the written video: dark, with light text
    corner = frames[:, 10:28, 10:200].max(axis=3)
    assert (corner < 110).mean() > 0.5 and ((corner > 190).sum(axis=(1, 2)) > 30).all()
