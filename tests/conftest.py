import os

import pytest

# Offscreen rendering without a display; must be set before mujoco/dm_control are imported.
os.environ.setdefault("MUJOCO_GL", "egl")


_STEPS_IN_PLACE = """
description = "two steps in place"
seed = {seed}
[start]
pose = [0.0, 0.0, 0.0]
[goal]
pose = [0.0, 0.0, 0.0]
velocity = 0.3
[[footsteps]]
foot = "left"
pose = [0.0156, 0.095, 0.0]
[[footsteps]]
foot = "right"
pose = [0.0156, -0.095, 0.0]
"""


@pytest.fixture
def steps_in_place_toml():
    """The text of a scene of two explicit steps in place (the shortest real episode), for a
    seed: ``steps_in_place_toml(seed)``."""
    return lambda seed: _STEPS_IN_PLACE.format(seed=seed)


@pytest.fixture
def brief_flat_summary():
    """summary.json (a dict) of 3 s of the flat scene's walking, without prediction or
    recording, in a folder `out_dir`, with `EpisodeOptions` fields `options`:
    ``brief_flat_summary(out_dir, **options)``."""
    import json

    from scenes import load_scene, resolve_scene
    from sim.episode import EpisodeOptions, run_episode

    def run(out_dir, **options):
        opts = EpisodeOptions(
            out_dir=out_dir,
            progress=False,
            record=False,
            optimizer=None,
            time_limit_s=3.0,
            **options,
        )
        run_episode(load_scene(resolve_scene("flat")), opts)
        return json.loads((out_dir / "summary.json").read_text())

    return run
