"""The figures and the table of `lola report` (see :mod:`scripts.report`): the paper's
Fig. 4 (swing height of the stepping-over step), Fig. 6 (the executed footholds), Fig. 7
(costs over iterations) and the table of Fig. 10, and the choice of the stepping-over step.

Every writer takes any object with ``.summary`` (the summary dict) and ``.step_details`` (a
list of `sim.episode.StepDetail` or look-alikes, such as `scripts.report.ReportInput`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robot.model import SOLE_BACK_M, SOLE_FRONT_M, SOLE_HALF_WIDTH_M
from scenes import footprint

FOOT_COLORS = {"left": "tab:blue", "right": "tab:green"}
OBSTACLE_COLOR = "orange"
FIG_SIZE_IN = (8.0, 4.5)
FIG_DPI = 100

STEP_RULE = (
    "largest heuristic vertical swing parameter (n3: dz, n7: max of the vertical control "
    "points); ties: the heuristic swing sole path passing horizontally closest to (or over) "
    "an obstacle, then smallest predicted obstacle distance, then largest V_ref, then earliest"
)


# --- helpers ---------------------------------------------------------------------------------


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def finite(x: Any) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def param_dz(params: Mapping | None) -> float | None:
    """The vertical swing parameter of a parameter dict: n3 ``dz``, n7 max of ``vertical``."""
    if not params:
        return None
    if "dz" in params:
        return finite(params["dz"])
    if "vertical" in params and params["vertical"]:
        return finite(max(params["vertical"]))
    return None


def param_h(params: Mapping | None) -> float | None:
    return finite(params.get("H")) if params else None


def _details_by_index(result) -> dict[int, Any]:
    return {int(d.index): d for d in result.step_details}


def swing_obstacle_distance(path_xyz: np.ndarray, outlines: Sequence[np.ndarray]) -> float | None:
    """Horizontal distance [m] between a swing sole path (n, 3) and obstacle outlines.

    Zero when the path passes over an obstacle; None without path or obstacles.
    """
    pts = np.asarray(path_xyz, float).reshape(-1, 3)[:, :2]
    if len(pts) == 0 or not outlines:
        return None
    pts = pts[np.unique(np.linspace(0, len(pts) - 1, min(len(pts), 25)).round().astype(int))]
    segments = list(zip(pts[:-1], pts[1:], strict=True)) or [(pts[0], pts[0])]
    return min(
        footprint.segment_polygon_distance(a, b, poly) for poly in outlines for a, b in segments
    )


def stepping_over_step(result, obstacles: Sequence = ()) -> int | None:
    """Index of the stepping-over step of a result (see the module doc), None: no steps."""
    steps = result.summary.get("steps", [])
    if not steps:
        return None
    details = _details_by_index(result)
    outlines = [obstacle_outline(ob) for ob in obstacles]

    def key(step: dict):
        dz = param_dz(step.get("params_ref"))
        d = details.get(int(step["index"]))
        near = dist = None
        if d is not None:
            near = swing_obstacle_distance(d.swing_ref_m, outlines)
            if np.size(d.predicted_min_distance_m):
                dist = finite(np.min(d.predicted_min_distance_m))
        cost = finite(step.get("cost_ref"))
        return (
            -math.inf if dz is None else round(dz, 9),
            -math.inf if near is None else -round(near, 9),
            -math.inf if dist is None else -round(dist, 9),
            -math.inf if cost is None else cost,
            -int(step["index"]),
        )

    return int(max(steps, key=key)["index"])


def outcome(summary: dict) -> str:
    if summary.get("fell"):
        text = f"FELL (stop_reason '{summary.get('stop_reason')}')"
    elif summary.get("reached_goal"):
        text = "reached the goal"
    else:
        text = f"did not reach the goal (stop_reason '{summary.get('stop_reason')}')"
    n = len(summary.get("collisions") or [])
    if n:
        text += f", {n} collision contact(s)"
    return text


def failed(summary: dict) -> bool:
    return bool(summary.get("fell") or summary.get("collisions") or not summary.get("reached_goal"))


def _save(fig, path: Path) -> None:
    fig.savefig(path, dpi=FIG_DPI)
    _pyplot().close(fig)


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)


# --- Fig. 4 ----------------------------------------------------------------------------------


def plot_fig4(path: Path, n7=None, n3=None, scene_name: str = "", obstacles: Sequence = ()) -> dict:
    """Vertical swing-foot path and swing-foot pitch before and after optimisation of the
    stepping-over step (two panels sharing the time axis).

    Args:
        path: The PNG to write.
        n7: The n7 optimised result (solid lines), or None.
        n3: The n3 optimised result (dashed line of its chosen set), or None.

    Returns:
        The plotted numbers: per variant step index, t [s] (from the step's start), z_ref
        and z_opt [m], pitch_ref and pitch_opt [deg].
    """
    plt = _pyplot()
    fig, (ax, ax_p) = plt.subplots(
        2, 1, figsize=(FIG_SIZE_IN[0], FIG_SIZE_IN[1] * 1.5), sharex=True
    )
    data: dict[str, Any] = {"rule": STEP_RULE}
    drawn = False
    for name, result, style in (("n7", n7, "-"), ("n3", n3, "--")):
        if result is None:
            continue
        index = stepping_over_step(result, obstacles)
        detail = _details_by_index(result).get(index) if index is not None else None
        if detail is None:
            data[name] = {"step": index, "t_s": [], "z_ref_m": [], "z_opt_m": []}
            continue
        data[name] = _fig4_variant((ax, ax_p), name, style, index, detail, with_ref=not drawn)
        drawn = True
    if drawn:
        ax.legend(loc="upper right", fontsize=8)
    else:
        _no_data(ax, "no optimised step to show")
    ax.set_ylabel("swing sole height z [m]")
    ax_p.set_ylabel("swing foot pitch [deg]\n(toe down +)")
    ax_p.set_xlabel("time within the step [s]")
    ax.set_title(f"Fig. 4: swing-foot height and pitch {scene_name}".strip())
    for a in (ax, ax_p):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return data


def _fig4_variant(axes, name: str, style: str, index: int, detail, with_ref: bool) -> dict:
    """One variant's curves in Fig. 4's two panels; the heuristic set's too (`with_ref`)."""
    ax, ax_p = axes
    t = np.asarray(detail.t_s, float)
    t = t - t[0] if t.size else t
    z_ref = np.asarray(detail.swing_ref_m, float).reshape(-1, 3)[:, 2]
    z_opt = np.asarray(detail.swing_opt_m, float).reshape(-1, 3)[:, 2]
    p_ref, p_opt = (
        np.degrees(np.zeros_like(z_ref) if a is None else np.asarray(a, float))
        for a in (detail.swing_pitch_ref_rad, detail.swing_pitch_opt_rad)
    )
    n = min(t.size, z_ref.size, z_opt.size, p_ref.size, p_opt.size)
    color = "tab:red" if name == "n7" else "tab:purple"
    if with_ref:
        label = f"before (heuristic set), step {index}"
        ax.plot(t[:n], z_ref[:n], color="0.6", lw=5, alpha=0.7, ls=style, label=label)
        ax_p.plot(t[:n], p_ref[:n], color="0.6", lw=5, alpha=0.7, ls=style)
    label = f"after optimisation ({name}), step {index}"
    ax.plot(t[:n], z_opt[:n], color=color, lw=2, ls=style, label=label)
    ax_p.plot(t[:n], p_opt[:n], color=color, lw=2, ls=style)
    return {
        "step": index,
        "t_s": t[:n].tolist(),
        "z_ref_m": z_ref[:n].tolist(),
        "z_opt_m": z_opt[:n].tolist(),
        "pitch_ref_deg": p_ref[:n].tolist(),
        "pitch_opt_deg": p_opt[:n].tolist(),
        "max_z_ref_m": float(z_ref[:n].max()) if n else None,
        "max_z_opt_m": float(z_opt[:n].max()) if n else None,
        "max_pitch_ref_deg": float(p_ref[:n].max()) if n else None,
        "max_pitch_opt_deg": float(p_opt[:n].max()) if n else None,
    }


# --- Fig. 6 ----------------------------------------------------------------------------------


def sole_corners(x: float, y: float, yaw: float) -> np.ndarray:
    """Sole rectangle (-0.08..+0.18 m along the foot, +-0.06 m across), CCW. # (4, 2)"""
    local = np.array(
        [
            [SOLE_FRONT_M, SOLE_HALF_WIDTH_M],
            [-SOLE_BACK_M, SOLE_HALF_WIDTH_M],
            [-SOLE_BACK_M, -SOLE_HALF_WIDTH_M],
            [SOLE_FRONT_M, -SOLE_HALF_WIDTH_M],
        ]
    )
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, -s], [s, c]]).T + np.array([x, y])


def obstacle_outline(obstacle) -> np.ndarray:
    """The obstacle's vertical projection as a convex polygon, CCW. # (k, 2)"""
    pos = np.asarray(obstacle.pos, float)
    shape = obstacle.shape
    theta = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
    circle = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    if shape == "box":
        return footprint.rectangle_corners(pos[:2], obstacle.yaw, *obstacle.size[:2])
    if shape == "sphere":
        return pos[:2] + obstacle.radius * circle
    if shape in ("capsule", "cylinder"):
        axis = np.asarray(obstacle.axis_world(), float)
        ends = [pos + s * 0.5 * obstacle.length * axis for s in (-1.0, 1.0)]
        if shape == "capsule":
            pts = np.vstack([e[:2] + obstacle.radius * circle for e in ends])
        else:
            u = np.cross(axis, [0.0, 0.0, 1.0])
            if np.linalg.norm(u) < 1e-12:
                u = np.array([1.0, 0.0, 0.0])
            u /= np.linalg.norm(u)
            v = np.cross(axis, u)
            ring = obstacle.radius * (np.outer(np.cos(theta), u) + np.outer(np.sin(theta), v))
            pts = np.vstack([e + ring for e in ends])[:, :2]
        return footprint.convex_hull_2d(pts)
    return footprint.convex_hull_2d(np.asarray(obstacle.vertices_world(), float)[:, :2])


def plot_fig6(
    path: Path,
    result,
    obstacles: Sequence = (),
    start=None,
    width_m: float = 0.19,
    scene_name: str = "",
) -> dict:
    """The executed step sequence from above with the obstacles.

    Args:
        path: The PNG to write.
        result: The episode (n3 optimised); its summary's ``steps[*].target`` are drawn.
        obstacles: The scene's obstacles (`scenes.Obstacle`).
        start: Optional start pose (x, y, yaw attributes): the standing feet, grey, unnumbered.
        width_m: Lateral distance of the standing feet [m].

    Returns:
        The drawn footholds and obstacle outlines.
    """
    plt = _pyplot()
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=FIG_SIZE_IN)
    pts: list[np.ndarray] = []
    outlines = []
    for ob in obstacles:
        poly = obstacle_outline(ob)
        outlines.append({"name": ob.name, "shape": ob.shape, "outline_xy_m": poly.tolist()})
        if len(poly) >= 3:
            ax.add_patch(Polygon(poly, closed=True, fc=OBSTACLE_COLOR, ec="darkorange", alpha=0.8))
        else:
            ax.plot(poly[:, 0], poly[:, 1], color=OBSTACLE_COLOR, lw=3)
        pts.append(poly)
    if start is not None:
        for foot, side in (("left", 1.0), ("right", -1.0)):
            x = start.x - side * 0.5 * width_m * math.sin(start.yaw)
            y = start.y + side * 0.5 * width_m * math.cos(start.yaw)
            poly = sole_corners(x, y, start.yaw)
            ax.add_patch(Polygon(poly, closed=True, fill=False, ec=FOOT_COLORS[foot], ls=":"))
            pts.append(poly)
    footholds = []
    for step in result.summary.get("steps", []):
        x, y, _z, yaw = (float(v) for v in step["target"][:4])
        foot = step["swing_foot"]
        poly = sole_corners(x, y, yaw)
        color = FOOT_COLORS.get(foot, "k")
        ax.add_patch(Polygon(poly, closed=True, fc=color, ec=color, alpha=0.35))
        ax.add_patch(Polygon(poly, closed=True, fill=False, ec=color, lw=1.2))
        cx, cy = poly.mean(axis=0)
        ax.text(cx, cy, str(step["index"]), ha="center", va="center", fontsize=7)
        footholds.append({"index": int(step["index"]), "foot": foot, "x": x, "y": y, "yaw": yaw})
        pts.append(poly)
    if pts:
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = 0.1 + 0.05 * float(np.max(hi - lo))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    else:
        _no_data(ax, "no steps")
    from matplotlib.patches import Patch

    ax.legend(
        handles=[
            Patch(fc=FOOT_COLORS["left"], alpha=0.5, label="left foot"),
            Patch(fc=FOOT_COLORS["right"], alpha=0.5, label="right foot"),
            Patch(fc=OBSTACLE_COLOR, label="obstacle"),
        ],
        loc="upper left",
        fontsize=8,
    )
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Fig. 6: executed step sequence (n3) {scene_name}".strip())
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return {"footholds": footholds, "obstacles": outlines}


# --- Fig. 7 ----------------------------------------------------------------------------------


def _neighbour_steps(result, center: int | None) -> list[int]:
    indices = [int(s["index"]) for s in result.summary.get("steps", [])]
    if center is None or center not in indices:
        return indices[:3]
    k = indices.index(center)
    lo = max(0, min(k - 1, len(indices) - 3))
    return indices[lo : lo + 3]


def plot_fig7(
    path: Path, results: Mapping[str, Any], scene_name: str = "", obstacles: Sequence = ()
) -> dict:
    """Cost over iterations of the stepping-over step and its neighbours, one panel each.

    Args:
        path: The PNG to write.
        results: Panel name -> result (``{"n7": ..., "n3": ...}``); each summary's
            ``steps[*].cost_history`` is drawn (iteration 0: the initial checked set).

    Returns:
        Per panel the stepping-over step and the cost histories drawn.
    """
    plt = _pyplot()
    from matplotlib.ticker import MaxNLocator

    names = [n for n, r in results.items() if r is not None]
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=FIG_SIZE_IN, sharey=True, squeeze=False)
    data: dict[str, Any] = {}
    for ax, name in zip(axes[0], names, strict=False):
        result = results[name]
        center = stepping_over_step(result, obstacles)
        by_index = {int(s["index"]): s for s in result.summary.get("steps", [])}
        panel = {"stepping_over_step": center, "costs": {}}
        for index in _neighbour_steps(result, center):
            hist = [
                v
                for v in (finite(c) for c in by_index[index].get("cost_history") or [])
                if v is not None
            ]
            panel["costs"][str(index)] = hist
            if hist:
                ax.plot(
                    range(len(hist)),
                    hist,
                    marker="o",
                    ms=3,
                    lw=2.0 if index == center else 1.2,
                    label=f"step {index}" + (" (stepping over)" if index == center else ""),
                )
        if any(panel["costs"].values()):
            ax.legend(fontsize=8)
        else:
            _no_data(ax, "no costs")
        ax.set_title(f"n_opt = {name[1:]}" if name in ("n3", "n7") else name)
        ax.set_xlabel("iteration")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, alpha=0.3)
        data[name] = panel
    axes[0][0].set_ylabel("cost V")
    fig.suptitle(f"Fig. 7: costs over iterations {scene_name}".strip())
    fig.tight_layout()
    _save(fig, path)
    return data


# --- Fig. 10 ---------------------------------------------------------------------------------


def _fmt(v: float | None, digits: int = 3) -> str:
    return "–" if v is None else f"{v:.{digits}g}" if abs(v) >= 10 else f"{v:.{digits}f}"


def fig10_rows(result) -> list[dict]:
    """Per step: dz and H of the heuristic and the chosen set, V_ref and V_opt."""
    rows = []
    for step in result.summary.get("steps", []):
        ref = step.get("params_ref")
        opt = step.get("params_opt") or ref
        rows.append(
            {
                "step": int(step["index"]),
                "dz_ref_m": param_dz(ref),
                "H_ref_m": param_h(ref),
                "dz_opt_m": param_dz(opt),
                "H_opt_m": param_h(opt),
                "V_ref": finite(step.get("cost_ref")),
                "V_opt": finite(step.get("cost_opt", step.get("cost_ref"))),
            }
        )
    return rows


def mean_cost_ratio(rows: Sequence[Mapping]) -> float | None:
    """Mean of V_opt / V_ref over the steps where both are finite and V_ref > 0."""
    ratios = [
        r["V_opt"] / r["V_ref"]
        for r in rows
        if r["V_ref"] is not None and r["V_opt"] is not None and r["V_ref"] > 0
    ]
    return float(np.mean(ratios)) if ratios else None


def write_fig10_table(
    path: Path, result, scene_name: str = "", variant: str = "n3", baseline=None
) -> dict:
    """The markdown table of the paper's Fig. 10 for one episode (n3 optimised).

    The header names the scene and the episode's outcome (a fall is stated); ``baseline``
    (the heuristic episode) adds its outcome. One table row per step, then a line with the
    mean V_opt / V_ref.
    """
    s = result.summary
    rows = fig10_rows(result)
    ratio = mean_cost_ratio(rows)
    lines = [f"# Fig. 10: planner vs optimised parameters, scene '{scene_name}' ({variant})", ""]
    status = outcome(s)
    if failed(s):
        lines.append(f"**The {variant} episode failed: the robot {status}.**")
    else:
        lines.append(f"The {variant} episode {status}.")
    if baseline is not None:
        lines.append(f"The heuristic episode (optimize=False) {outcome(baseline.summary)}.")
    lines += [
        "",
        "| Step | Ref. dz [m] | Ref. H [m] | Opt. dz [m] | Opt. H [m] | V_ref | V_opt |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['step']} | {_fmt(r['dz_ref_m'])} | {_fmt(r['H_ref_m'])} | "
            f"{_fmt(r['dz_opt_m'])} | {_fmt(r['H_opt_m'])} | {_fmt(r['V_ref'], 3)} | "
            f"{_fmt(r['V_opt'], 3)} |"
        )
    lines += [
        "",
        f"Mean V_opt/V_ref: {'–' if ratio is None else f'{ratio:.3f}'} (over {len(rows)} steps)",
        "",
    ]
    path.write_text("\n".join(lines))
    return {"variant": variant, "outcome": status, "rows": rows, "mean_V_opt_over_V_ref": ratio}
