"""The table of `lola suite`: rows, totals, suite.md and suite.json from episode records.

``DIR/suite.json`` and ``DIR/suite.md`` hold one row per scene and combination, grouped by
combination:

- ``goal``: episodes with the expected outcome (the goal reached, or for a scene with
  ``expect = "unreachable"`` the stop reason "unreachable") out of the episodes run;
- ``fell``: episodes that ended with a fall; ``collisions``: collision entries summed over the
  episodes; ``collision_episodes``: episodes with at least one;
- ``min_clearance_m``: the smallest ``metrics.min_clearance_m`` over obstacles and seeds
  (None without obstacles);
- ``infeasible_ref_steps``: steps whose heuristic set was predicted infeasible
  (``feasible_ref`` False);
- ``mean_cost_ratio``: mean over all steps (all seeds) of ``cost_opt / cost_ref`` (V_opt /
  V_ref), optimized mode only; steps without a finite positive ``cost_ref`` are left out;
- ``plan_time_ms_median``, ``plan_time_ms_max``: the planning (and optimisation) wall time
  per step over all steps; ``budget_ratio_max``: the largest ``plan_time_s / step_time_s``
  over the walking steps (the budget is the step's own time; a step planned standing, the
  first plan, has its search's own limit and is left out);
- ``real_time_factor``: mean over the episodes of sim time over wall time;
- ``over_budget_seeds``: the episodes with a walking step planned for longer than its
  budget (the combination's ``budget``, else the step's own time).

An episode that cannot run (the scene does not load, or any exception inside the episode)
is recorded with ``"error": "<one line>"``; a row whose episodes all failed says
``error: <one line>``. A worker that dies is retried once, then its episode is an error
row. Totals per combination: episodes run, goals (expected outcomes), falls,
collisions, episodes with a collision, errors.

The writers (:func:`aggregate`, :func:`suite_markdown`, :func:`write_suite`) take plain
episode records, so they can be used on stored or synthetic summaries.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Iterable, Sequence
from pathlib import Path

FILES = {"json": "suite.json", "md": "suite.md"}


def episode_ok(summary: dict) -> bool:
    """The expected outcome: goal reached, or the unreachable stop when that is expected."""
    if summary.get("expect") == "unreachable":
        return summary.get("stop_reason") == "unreachable"
    return bool(summary.get("reached_goal"))


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def over_budget(summary: dict, budget_s: float | None) -> tuple[float | None, bool]:
    """(the largest plan time of the episode's walking steps [s], did a walking step plan
    longer than its budget?): `budget_s` [s], or the step's own time when None. The first
    plan, made standing, has its search's own limit and is left out."""
    worst, over = None, False
    for s in summary.get("steps", []):
        if s.get("standing") or not _finite(s.get("plan_time_s")):
            continue
        limit = budget_s if budget_s is not None else s.get("step_time_s")
        worst = s["plan_time_s"] if worst is None else max(worst, s["plan_time_s"])
        over = over or (_finite(limit) and s["plan_time_s"] > limit)
    return worst, over


def _budget(record: dict) -> float | None:
    value = record.get("grid", {}).get("budget")
    return float(value) if _finite(value) else None


def aggregate_row(scene: str, combination: str, records: Sequence[dict]) -> dict:
    """One row of the table from the records of one scene and combination."""
    mode = records[0]["mode"]
    ok = [r["summary"] for r in records if "summary" in r]
    flagged = [
        r.get("seed")
        for r in records
        if "summary" in r and over_budget(r["summary"], _budget(r))[1]
    ]
    errors = [{"seed": r.get("seed"), "error": r["error"]} for r in records if "error" in r]
    steps = [s for summary in ok for s in summary.get("steps", [])]
    clearances = [
        v
        for summary in ok
        for v in summary.get("metrics", {}).get("min_clearance_m", {}).values()
        if _finite(v)
    ]
    plan_ms = [1e3 * s["plan_time_s"] for s in steps if _finite(s.get("plan_time_s"))]
    budget = [
        s["plan_time_s"] / s["step_time_s"]
        for s in steps
        if _finite(s.get("plan_time_s")) and _finite(s.get("step_time_s")) and s["step_time_s"] > 0
        and not s.get("standing")
    ]
    ratios = [
        s["cost_opt"] / s["cost_ref"]
        for s in steps
        if _finite(s.get("cost_ref")) and _finite(s.get("cost_opt")) and s["cost_ref"] > 0
    ]
    excess = [
        summary["metrics"]["joint_limit_excess_deg"]["deg"]
        for summary in ok
        if "joint_limit_excess_deg" in summary.get("metrics", {})
    ]
    rtf = [summary["metrics"]["real_time_factor"] for summary in ok if "metrics" in summary]
    rtf = [v for v in rtf if _finite(v)]
    expects = sorted({summary.get("expect", "reached") for summary in ok})
    return {
        "scene": scene,
        "mode": mode,
        "combination": combination,
        "grid": records[0].get("grid", {}),
        "episodes": len(ok),
        "errors": errors,
        "expect": expects[0] if len(expects) == 1 else expects,
        "goal": sum(episode_ok(s) for s in ok),
        "reached_goal": sum(bool(s.get("reached_goal")) for s in ok),
        "stop_reasons": sorted({str(s.get("stop_reason")) for s in ok}),
        "fell": sum(bool(s.get("fell")) for s in ok),
        "collisions": sum(len(s.get("collisions", [])) for s in ok),
        "collision_episodes": sum(bool(s.get("collisions")) for s in ok),
        "min_clearance_m": min(clearances) if clearances else None,
        "steps": len(steps),
        "infeasible_ref_steps": sum(s.get("feasible_ref") is False for s in steps),
        "repaired_steps": sum(
            s.get("feasible_ref") is False and s.get("feasible_opt") is True for s in steps
        ),
        "executed_infeasible_steps": sum(s.get("feasible_opt") is False for s in steps),
        "joint_limit_excess_deg_max": max(excess) if excess else None,
        "mean_cost_ratio": statistics.fmean(ratios) if mode == "optimized" and ratios else None,
        "plan_time_ms_median": statistics.median(plan_ms) if plan_ms else None,
        "plan_time_ms_max": max(plan_ms) if plan_ms else None,
        "budget_ratio_max": max(budget) if budget else None,
        "real_time_factor": statistics.fmean(rtf) if rtf else None,
        "over_budget_seeds": flagged,
    }


def aggregate(records: Iterable[dict]) -> dict:
    """Rows per scene and combination (in the order first met) and totals per combination.

    Args:
        records: ``{"scene", "mode", "combination", "grid", "seed", "out_dir", "summary":
            summary.json}`` or with ``"error": "<one line>"`` instead of ``"summary"``
            (without ``combination``, the mode is the combination).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["scene"], r.get("combination", r["mode"])), []).append(r)
    rows = [aggregate_row(scene, comb, rs) for (scene, comb), rs in groups.items()]
    totals = {}
    for comb in dict.fromkeys(r["combination"] for r in rows):
        mine = [r for r in rows if r["combination"] == comb]
        totals[comb] = {
            key: sum(r[key] for r in mine)
            for key in (
                "episodes",
                "goal",
                "fell",
                "collisions",
                "collision_episodes",
                "infeasible_ref_steps",
                "repaired_steps",
                "executed_infeasible_steps",
            )
        }
        excess = [
            r["joint_limit_excess_deg_max"]
            for r in mine
            if _finite(r.get("joint_limit_excess_deg_max"))
        ]
        totals[comb]["joint_limit_excess_deg_max"] = max(excess) if excess else None
        totals[comb]["errors"] = sum(len(r["errors"]) for r in mine)
        totals[comb]["over_budget"] = sum(len(r["over_budget_seeds"]) for r in mine)
    return {"rows": rows, "totals": totals}


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def suite_markdown(result: dict, title: str = "lola suite", note: str = "") -> str:
    """The table of :func:`aggregate` as Markdown, the rows grouped by combination; `note`:
    a line under the title (e.g. that the suite was interrupted)."""
    head = (
        "| scene | combination | goal | fell | collisions (episodes) | min clearance [m] | "
        "infeasible heuristic steps | mean V_opt/V_ref | plan time median / max [ms] | "
        "max plan time / step time | real-time factor | over budget |"
    )
    lines = [f"# {title}", ""] + ([note, ""] if note else []) + [head, "|" + "---|" * 12]
    for r in sorted(result["rows"], key=lambda r: list(result["totals"]).index(r["combination"])):
        if r["errors"] and not r["episodes"]:
            first = r["errors"][0]["error"].replace("|", "\\|")
            more = f" (and {len(r['errors']) - 1} more)" if len(r["errors"]) > 1 else ""
            lines.append(
                f"| {r['scene']} | {r['combination']} | error: {first}{more} |" + " - |" * 9
            )
            continue
        goal = f"{r['goal']}/{r['episodes']}"
        if r["expect"] == "unreachable":
            goal += " (unreachable expected)"
        if r["errors"]:
            goal += f", {len(r['errors'])} error(s)"
        plan = f"{_num(r['plan_time_ms_median'], '.0f')} / {_num(r['plan_time_ms_max'], '.0f')}"
        flagged = r["over_budget_seeds"]
        cells = [
            r["scene"],
            r["combination"],
            goal,
            str(r["fell"]),
            f"{r['collisions']} ({r['collision_episodes']})",
            _num(r["min_clearance_m"], ".3f"),
            f"{r['infeasible_ref_steps']}/{r['steps']}",
            _num(r["mean_cost_ratio"], ".3f"),
            plan,
            _num(r["budget_ratio_max"], ".2f"),
            _num(r["real_time_factor"], ".2f"),
            f"**{len(flagged)}** (seed {', '.join(map(str, flagged))})" if flagged else "0",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Totals per combination",
        "",
        "| combination | episodes | goals | falls | collisions | episodes with collision | "
        "errors | infeasible heuristic steps | repaired | executed infeasible | "
        "largest joint excess past its margined range [deg] | over budget |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for comb, t in result["totals"].items():
        lines.append(
            f"| {comb} | {t['episodes']} | {t['goal']} | {t['fell']} | {t['collisions']} | "
            f"{t['collision_episodes']} | {t['errors']} | {t.get('infeasible_ref_steps', '-')} | "
            f"{t.get('repaired_steps', '-')} | {t.get('executed_infeasible_steps', '-')} | "
            f"{_num(t.get('joint_limit_excess_deg_max'), '.2f')} | {t.get('over_budget', 0)} |"
        )
    errors = [(r, e) for r in result["rows"] for e in r["errors"]]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [
            f"- {r['scene']} / {r['combination']} / seed "
            f"{'-' if e['seed'] is None else e['seed']}: {e['error']}"
            for r, e in errors
        ]
    lines += [
        "",
        "goal: episodes with the expected outcome out of those run. min clearance: over "
        "obstacles and seeds. mean V_opt/V_ref: optimized mode only. A step's budget is the "
        "combination's budget, else its own step time; over budget: episodes with a walking "
        "step planned for longer than its budget.",
    ]
    return "\n".join(lines) + "\n"


def write_suite(
    out_dir: Path, records: Sequence[dict], options: dict | None = None, note: str = ""
) -> dict:
    """Write ``suite.json`` and ``suite.md`` into ``out_dir`` (each whole or not at all);
    returns the JSON content."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = aggregate(records)
    episodes = []
    for r in records:
        e = {k: r[k] for k in ("scene", "mode", "combination", "grid", "seed", "out_dir") if k in r}
        e.setdefault("combination", r["mode"])
        if "summary" in r:
            s = r["summary"]
            worst, over = over_budget(s, _budget(r))
            e.update(
                {k: s.get(k) for k in ("reached_goal", "fell", "stop_reason", "expect")},
                ok=episode_ok(s),
                collisions=len(s.get("collisions", [])),
                plan_time_s_max=worst,
                over_budget=over,
            )
        else:
            e["error"] = r["error"]
        episodes.append(e)
    content = {"options": options or {}, **result, "episodes": episodes}
    for key, text in (
        ("json", json.dumps(content, indent=2) + "\n"),
        ("md", suite_markdown(result, note=note)),
    ):
        tmp = out_dir / f".{FILES[key]}.tmp"
        tmp.write_text(text)
        tmp.replace(out_dir / FILES[key])
    return content


