"""The step length and step time a shipped scene's description states (`lola list`) are
what the program walks.

Convention (README, "Scene files"): a description states a step length as ``<L> m steps``
and a step time as ``steps of <T> s`` or ``T_step <T> s`` (decimal numbers, e.g. "0.29 m
steps of 0.76 s"). A description that puts a length or a time beside the word "step" in
any other form ("steps of 0.3 m", "0.8 s step time", "step length 0.3 m") fails
`test_step_numbers_follow_the_convention`, so that no stated number goes unchecked ("step
over a 0.1 m bar" is not a step number).

For every shipped scene that states one, `test_stated_steps_match_a_deterministic_run`
runs ``lola run SCENE --no-optimize --deterministic`` (into tmp_path) and compares, over
its walking steps (summary.json's ``steps`` without those planned standing, the first one
among them, and without the closing step, the last), the median of

- the step length: the forward distance from the stance foot's foothold to the new one,
  along the stance foot's heading (the stance frame's x: for step i,
  (target_i - target_{i-1}) . (cos yaw_{i-1}, sin yaw_{i-1})), within 0.01 m;
- the step time ``step_time_s``, within 0.02 s.
"""

import json
import math
import re
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from scenes import list_scenes, load_scene

ROOT = Path(__file__).resolve().parent.parent
LENGTH_TOL_M = 0.01
TIME_TOL_S = 0.02

_NUMBER = r"(\d+(?:\.\d+)?)"
LENGTH = re.compile(rf"\b{_NUMBER} m steps\b")
TIME = re.compile(rf"(?:\bsteps of|\bT_step) {_NUMBER} s\b")
#: The word "step" as a step's (not "step over"), and a length or a time.
STEP_WORD = re.compile(r"\b(?:steps?|T_step|stride|cadence)\b(?! over)", re.IGNORECASE)
MEASURE = re.compile(r"\d+(?:\.\d+)?\s*(?:m|cm|mm|s|ms)\b")


def stated_steps(description: str) -> dict:
    """{"length_m": L, "time_s": T} as far as `description` states them by the convention.

    Raises:
        AssertionError: A clause (between , ; : and brackets) names a step and holds a
            length or a time outside the convention, or a quantity is stated twice."""
    claims = {}
    for key, pattern in (("length_m", LENGTH), ("time_s", TIME)):
        found = pattern.findall(description)
        assert len(found) <= 1, f"{description!r} states the step's {key} {len(found)} times"
        if found:
            claims[key] = float(found[0])
    rest = TIME.sub(" ", LENGTH.sub(" ", description))
    for clause in step_number_clauses(rest):
        raise AssertionError(
            f"{description!r}: {clause.strip()!r} states a step number outside the convention "
            "'<L> m steps', 'steps of <T> s' / 'T_step <T> s' (tests/test_scene_descriptions.py)"
        )
    return claims


def step_number_clauses(text: str) -> list[str]:
    """The clauses of `text` (between , ; : and brackets) that name a step and hold a length
    or a time."""
    return [c for c in re.split(r"[,;:()]", text) if STEP_WORD.search(c) and MEASURE.search(c)]


def _claims() -> dict[str, dict]:
    out = {}
    for path in list_scenes():
        scene = load_scene(path)
        claims = stated_steps(scene.description)
        if claims:
            out[scene.name] = claims
    return out


def walked_steps(summary: dict) -> tuple[list[float], list[float]]:
    """(step lengths [m], step times [s]) of the walking steps of a summary.json (module
    docstring)."""
    steps = summary["steps"]
    lengths, times = [], []
    for before, step in zip(steps[:-2], steps[1:-1], strict=True):
        if step["standing"]:
            continue
        x0, y0, _, yaw0 = before["target"]
        x1, y1 = step["target"][:2]
        lengths.append((x1 - x0) * math.cos(yaw0) + (y1 - y0) * math.sin(yaw0))
        times.append(step["step_time_s"])
    return lengths, times


def test_step_numbers_follow_the_convention():
    assert stated_steps("flat: 4 m straight, 0.29 m steps of 0.76 s") == {
        "length_m": 0.29,
        "time_s": 0.76,
    }
    assert stated_steps("step over low obstacles, T_step 0.8 s") == {"time_s": 0.8}
    assert stated_steps("step over a 0.1 m bar, then walk around a 0.3 m block") == {}
    assert stated_steps("a push of 8 N s in mid-step, at 3 s a goal 1 m left") == {}
    for other_form in (
        "flat, steps of 0.3 m",
        "flat, 0.8 s steps",
        "flat, step length 0.3 m",
        "flat, step time 0.8 s",
        "flat, 0.3 m steps, 0.8 s per step",
    ):
        with pytest.raises(AssertionError, match="outside the convention"):
            stated_steps(other_form)
    _claims()  # every shipped description follows it


def test_every_stated_step_number_is_checked():
    """Every shipped scene whose description puts a length or a time beside a step, read
    without the convention, is one the episode test runs: none passes silently."""
    mentioned = {
        scene.name
        for scene in map(load_scene, list_scenes())
        if step_number_clauses(scene.description)
    }
    claims = _claims()
    assert claims, "no shipped description states a step length or time: nothing is checked"
    assert "flat" in claims
    assert mentioned <= set(claims), f"unchecked step numbers in {sorted(mentioned - set(claims))}"


@pytest.mark.episode
@pytest.mark.parametrize("name", sorted(_claims()))
def test_stated_steps_match_a_deterministic_run(name, tmp_path):
    claims = _claims()[name]
    r = subprocess.run(
        [sys.executable, "-m", "scripts.cli", "run", name, "--no-optimize", "--deterministic",
         "--quiet", "--out", str(tmp_path)],
        capture_output=True, text=True, cwd=ROOT, timeout=900,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    lengths, times = walked_steps(json.loads((tmp_path / "summary.json").read_text()))
    assert len(lengths) >= 3, f"{name}: only {len(lengths)} walking steps"
    walked = {"length_m": statistics.median(lengths), "time_s": statistics.median(times)}
    tolerance = {"length_m": LENGTH_TOL_M, "time_s": TIME_TOL_S}
    for key, stated in claims.items():
        assert abs(walked[key] - stated) <= tolerance[key], (
            f"{name}'s description states {key} {stated}, a deterministic run walks "
            f"{walked[key]:.3f} (median over {len(lengths)} walking steps)"
        )
