"""`lola run`'s progress bar (`sim.run_progress`), its last line, Ctrl-C and an unwritable
`--out`, as a user meets them."""

import io
import json
import signal
import subprocess
import sys
import threading
from pathlib import Path

from scripts import cli
from sim.run_progress import RunProgress

ROOT = Path(__file__).resolve().parent.parent


def lola(*args, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "scripts.cli", *args],
        capture_output=True, text=True, cwd=ROOT, timeout=timeout,
    )  # fmt: skip


def last_bar(stderr: str) -> str:
    """The bar's last state (tqdm rewrites its line with carriage returns)."""
    return stderr.replace("\n", "\r").strip("\r").split("\r")[-1]


def test_the_bar_counts_steps_against_the_plan_and_ends_at_100_at_the_goal():
    out = io.StringIO()
    bar = RunProgress("course", True, out)
    bar.status("first plan, standing (search up to 10 s)")
    assert "first plan, standing" in last_bar(out.getvalue())
    bar.planned(0, 20)
    bar.walked(5, 4.0)
    assert "5/20 steps" in last_bar(out.getvalue()) and " 25%" in last_bar(out.getvalue())
    bar.planned(5, None)  # a partial plan: the total stays
    assert "5/20 steps" in last_bar(out.getvalue())
    bar.planned(5, 17)  # a detour: the goal is further
    assert "5/22 steps" in last_bar(out.getvalue())
    assert bar.finish(21, 15.0, True, "goal") == "goal reached"
    end = last_bar(out.getvalue())
    assert "100%" in end and "21/21 steps" in end and "goal reached" in end


def test_the_bar_stops_where_it_stands_and_names_the_reason():
    out = io.StringIO()
    bar = RunProgress("course", True, out)
    bar.planned(0, 20)
    bar.walked(6, 5.0)
    assert bar.finish(6, 5.5, False, "fell") == "stopped: fell"
    end = last_bar(out.getvalue())
    assert "6/20 steps" in end and " 30%" in end and "stopped: fell" in end


def test_quiet_writes_nothing():
    out = io.StringIO()
    bar = RunProgress("course", False, out)
    bar.status("first plan, standing")
    bar.planned(0, 3)
    bar.walked(1, 1.0)
    bar.finish(1, 1.0, False, "time_limit")
    assert out.getvalue() == ""


def test_a_run_to_the_goal_ends_at_100_and_says_so(tmp_path):
    r = lola("run", "flat", "--no-optimize", "--deterministic", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    end = last_bar(r.stderr)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    steps = len(summary["steps"])
    assert "100%" in end and f"{steps}/{steps} steps" in end and "goal reached" in end
    assert "predicting step 1" in r.stderr  # --no-optimize: the steps are predicted only
    last = r.stdout.strip().splitlines()[-1]
    assert last == f"goal reached in {steps} steps; none executed with an infeasible predicted set"


def test_a_run_that_stops_names_the_reason_last(tmp_path):
    r = lola("run", "flat", "--no-optimize", "--deterministic", "--time-limit", "3",
             "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    end = last_bar(r.stderr)
    assert "stopped: time_limit" in end and "100%" not in end
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("goal not reached: time_limit after ")
    assert "none executed with an infeasible predicted set" in last


def test_the_first_plan_is_announced_before_it_is_made(tmp_path):
    """The status line names the standing first plan and its own limit before the search
    (paper_experiment: the A* planner)."""
    r = lola("run", "paper_experiment", "--no-optimize", "--time-limit", "0.5",
             "--out", str(tmp_path / "out"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "first plan, standing (search up to 10 s)" in r.stderr


def _default_sigint():
    # a pytest started in the background by a non-interactive shell (as CI may start it)
    # passes SIGINT on ignored, and Python then leaves it ignored: give the child the
    # default, as a user's terminal would
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_ends_a_run_with_one_line_exit_130_and_a_partial_summary(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "scripts.cli", "run", "flat", "--no-optimize",
         "--deterministic", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    err: list[str] = []
    walking = threading.Event()

    def read():
        while chunk := proc.stderr.read(64):
            err.append(chunk)
            if "walking step 1" in "".join(err):
                walking.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert walking.wait(240), "".join(err)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    reader.join(30)  # the reader alone reads stderr, to its end
    stdout = proc.stdout.read()
    stderr = "".join(err)
    assert proc.returncode == cli.INTERRUPTED_EXIT == 130
    assert "Traceback" not in stderr and stdout == ""
    tail = stderr.strip().splitlines()[-1]
    assert tail.startswith("lola: interrupted (Ctrl-C) at t = ") and "summary.json" in tail
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["stop_reason"] == "interrupted"
    assert summary["reached_goal"] is False and len(summary["steps"]) >= 1


def test_an_unwritable_out_is_one_line_and_exit_2(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    r = lola("run", "flat", "--out", str(blocker / "out"), timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "cannot write there" in r.stderr and str(blocker / "out") in r.stderr


def _record(standing: bool) -> dict:
    return {
        "index": 0, "swing_foot": "left", "target": [0.3, 0.1, 0.0, 0.0],
        "step_time_s": 0.8, "plan_time_s": 3.5, "budget_s": 0.8, "standing": standing,
        "params_ref": {"dz": 0.05},
    }  # fmt: skip


def test_the_step_log_and_plots_keep_the_standing_plan_apart_from_walking_steps():
    from sim.recording_steps import step_scalars, step_text

    standing, walking = _record(True), _record(False)
    assert "standing_plan_time_s" in step_scalars(standing)
    assert "plan_time_s" not in step_scalars(standing)
    assert "plan_time_s" in step_scalars(walking)
    assert "standing_plan_time_s" not in step_scalars(walking)
    assert "planned standing in 3.500 s" in step_text(standing)
    assert "of its budget" not in step_text(standing)
    assert "plan 3.500 s of its budget 0.800 s" in step_text(walking)


def test_the_last_line_names_the_steps_executed_with_an_infeasible_set_and_why():
    from sim.summary import executed_infeasible

    steps = [
        {"index": 4, "feasible_opt": True, "reason_opt": "feasible"},
        {"index": 5, "feasible_opt": False, "reason_opt": "joint_limit"},
        {"index": 6, "feasible_opt": False, "reason_ref": "collision"},
        {"index": 7},  # no prediction (no optimiser)
    ]
    bad = executed_infeasible(steps)
    assert bad == [{"index": 5, "reason": "joint_limit"}, {"index": 6, "reason": "collision"}]
    summary = {
        "steps": steps, "reached_goal": True, "stop_reason": "goal", "stop_message": "",
        "metrics": {"executed_infeasible_steps": bad}, "rejected_steps": [{"index": 8}],
    }  # fmt: skip
    assert cli.run_verdict(summary) == (
        "goal reached in 4 steps; 2 executed with an infeasible predicted set: "
        "step 5 (joint_limit), step 6 (collision); 1 rejected as infeasible (the robot "
        "stopped instead)"
    )
