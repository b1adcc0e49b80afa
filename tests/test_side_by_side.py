"""scripts/side_by_side.py: --descent-to-budget zeroes the descent's tolerances (and only
then), the figures read a summary's walking steps, and bad input is one line, exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from scripts import side_by_side

SCRIPT = Path(side_by_side.__file__)


def test_descent_to_budget_zeroes_the_tolerances():
    default = side_by_side.optimizer_config(False).descent
    forced = side_by_side.optimizer_config(True).descent
    assert default.rel_tol > 0 and default.step_tol > 0
    assert (forced.rel_tol, forced.step_tol) == (0.0, 0.0)
    assert forced.max_iterations == default.max_iterations


def test_the_figures_of_a_summary():
    summary = {
        "stop_reason": "goal",
        "metrics": {"budget_overruns": 0},
        "steps": [
            {"standing": True, "budget_s": 10.0, "plan_time_s": 3.0, "iterations": 0},
            {"budget_s": 0.7, "plan_time_s": 0.35, "iterations": 4},
            {"budget_s": 1.0, "plan_time_s": 0.9, "iterations": 8},
        ],
    }
    f = side_by_side.budget_figures(summary)
    assert f["walking_steps"] == 2
    assert f["max_plan_over_budget"] == 0.9
    assert f["median_iterations"] == 6.0


def test_bad_input_is_one_line():
    for args in (["flat"], ["flat", "no_such_scene"]):
        r = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)
        assert r.returncode == 2, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
