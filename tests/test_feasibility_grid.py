"""scripts/feasibility_grid.py: the verdicts it prints are the prediction's, bad input exits 2."""

import subprocess
import sys

import pytest

from scripts.feasibility_grid import main


def test_grid_reports_the_prediction_of_each_set(capsys, tmp_path):
    # bar_step_over's step 2 swings over the bar (its scene clearance, 0.1 m, is the step's
    # dz floor: the grid clips 0.03 up to it, as the optimiser would; its 0.54 m step has a
    # single H, the one that keeps the rear ankle in range, so 0.85 is clipped to 0.871):
    # at 0.1 m the step is feasible, at the highest swing (0.32 m) the legs cannot follow
    # inside their ranges (joint_limit)
    args = ["bar_step_over", "--step", "2", "--dz", "0.03,0.32", "--dy=0", "--H", "0.85"]
    assert main([*args, "--out", str(tmp_path / "episode")]) == 0
    assert (tmp_path / "episode" / "summary.json").is_file()  # the episode's, not the repo's
    out = capsys.readouterr().out.splitlines()
    rows = {
        (float(r.split()[0]), float(r.split()[2])): r
        for r in out
        if r[:7].strip().replace(".", "").isdigit()
    }
    assert sorted(rows) == [(0.1, 0.871), (0.32, 0.871)]
    verdicts = {key: row.split()[3] for key, row in rows.items()}
    assert verdicts[(0.1, 0.871)] == "feasible" and verdicts[(0.32, 0.871)] == "joint_limit"
    n_feasible = sum(v == "feasible" for v in verdicts.values())
    assert out[-1] == f"feasible: {n_feasible} of 2 sets"


@pytest.mark.parametrize(
    "args, message",
    [
        (["no_such_scene"], "error:"),
        (["flat", "--dz", "a,b"], "expected comma-separated numbers"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message):
    r = subprocess.run(
        [sys.executable, "scripts/feasibility_grid.py", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr
