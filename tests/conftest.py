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


#: What the test suite may leave in the checkout: caches (Python's and numba's
#: __pycache__, pytest's, ruff's, hypothesis' example database) and the install's egg-info.
_CACHES = ("__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis", ".egg-info")


def _checkout_status(root) -> set[str] | None:
    """`git status --porcelain --ignored` of the checkout as a set of lines, None outside a
    git checkout."""
    import subprocess

    try:
        r = subprocess.run(
            ["git", "status", "--porcelain", "--ignored", "--untracked-files=all"],
            cwd=root, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return None
    lines = set()
    for line in r.stdout.splitlines():
        path = root / line[3:]
        if line.startswith("!!") and path.is_file():
            # an ignored file that exists before and after may still have been rewritten
            st = path.stat()
            line += f" ({st.st_size} B, {st.st_mtime_ns})"
        lines.add(line)
    return lines


@pytest.fixture(scope="session", autouse=True)
def the_checkout_is_left_as_it_was():
    """Tests write only into temporary folders: after the session nothing is new or changed
    in the checkout but caches (`_CACHES`); else the session ends with an error naming the
    files."""
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    before = _checkout_status(root)
    yield
    after = _checkout_status(root)
    if before is None or after is None:
        return  # not a git checkout (e.g. an unpacked sdist): nothing to compare
    new = sorted(
        line for line in after - before if not any(c in line for c in _CACHES)
    )
    if new:
        pytest.fail(f"the tests wrote into the checkout: {new[:10]}", pytrace=False)


@pytest.fixture(scope="session")
def ray_instance():
    """One local Ray instance of 2 CPUs shared by the tests that need it (shut down after
    the session); the tests skip when Ray, the [cluster] extra, is not installed."""
    ray = pytest.importorskip(
        "ray", reason="Ray is not installed (the [cluster] extra: pip install -e '.[cluster]')"
    )
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()
