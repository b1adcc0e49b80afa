"""`lola generate --seed N [--difficulty D] [--count K] --out DIR`: random obstacle courses.

Writes K scene files ``gen_<difficulty>_<seed>_<k>.toml`` (k = 0 .. K-1) in the documented
scene format (:mod:`scenes.scene_file`). The start is the origin facing +x, the goal lies
3.5-6 m ahead (lateral offset within +-0.3 m, yaw 0) at 0.3 m/s. Obstacles are placed one
after another along the way, at least ``0.8 m`` past the start and ``0.9 m`` short of the
goal; none overlaps the keep-out rectangle (0.7 m along x 0.8 m across, more than the
0.30 x 0.40 m stance footprint) around the start or the goal.

Difficulty, by content:

- ``easy``: 2-3 tall obstacles to walk around: vertical posts (cylinders, radius
  0.08-0.14 m, 1.0-1.5 m high) or boxes (0.2-0.45 m x 0.2-0.5 m, 0.6-1.2 m high), each
  within 0.3 m of the straight line, no yaw. No low bars. Goal 3.5-6 m ahead.
- ``medium``: one bar to step over (a box 0.06-0.10 m high, 0.05-0.12 m deep along the
  path, 1.4-2.0 m long across it, centred within 0.15 m of the line), one passage between
  two boxes (0.8-1.2 m long, 0.6-1.0 m high) whose facing sides are 0.65-0.79 m apart, and
  1-2 posts to walk around; about 0.7-1.1 m between consecutive items, no yaw. Goal 4-6 m.
- ``hard``: two bars (same sizes), one passage 0.60-0.69 m wide and 2-3 posts, about
  0.6-0.85 m between consecutive items, every bar, passage and box yawed by up to
  +-0.35 rad (a passage turns as a whole about its centre, the width is measured across its
  own axis). Goal 4.5-6 m.

Obstacle names say what they are: ``bar_<i>``, ``passage_left``/``passage_right``,
``post_<i>``, ``box_<i>``.

Route check: each course is written only if the A* footstep planner
(:class:`planner.astar_footsteps.AStarFootsteps` with ``AStarConfig(deterministic=True)``)
finds a plan to the goal from the start feet (sole frames at start + R(yaw)
(0, +-0.095) m, where MuJoCo puts them at `home`) within its first plan's expansions: the
plan an episode's first planning finds and commits to (the planner replans before every
step, but keeps a committed plan that still holds), at most :data:`MAX_ROUTE_STEPS` steps
long. A course
that fails is drawn again from the next sub-seed (up to :data:`MAX_ATTEMPTS` attempts);
only if every attempt fails is the last one written with ``expect = "unreachable"``. The
check runs on the scene as parsed from the written text (rounded numbers), and every file
is read back with :func:`scenes.load_scene`.

Reproducibility: course k, attempt a draws from ``numpy.random.default_rng([seed, k, a])``,
so the same seed gives byte-identical files, and a file does not depend on ``--count``.
"""

from __future__ import annotations

import argparse
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scripts.arguments import non_negative_int, positive_int
from scripts.exceptions import UsageError

DIFFICULTIES = ("easy", "medium", "hard")
MAX_ROUTE_STEPS = 40  # longest route [steps]
MAX_ATTEMPTS = 20  # sub-seeds tried per course
VELOCITY_MPS = 0.3
SOLE_OFFSET_M = (0.0, 0.095)  # sole frames from the start pose (the sole midpoint) [m]
KEEP_OUT_M = (0.7, 0.8)  # rectangle kept free around start and goal (along, across) [m]
FIRST_X_M = 0.8  # first obstacle at least this far past the start [m]
LAST_MARGIN_M = 0.9  # last obstacle at least this far short of the goal [m]
FLOAT_DIGITS = 5  # sizes and positions are drawn in mm; half-heights need 0.5 mm

BAR_HEIGHT_M = (0.06, 0.10)
BAR_DEPTH_M = (0.05, 0.12)
BAR_LENGTH_M = (1.4, 2.0)
PASSAGE_WIDTH_M = {"medium": (0.65, 0.79), "hard": (0.60, 0.69)}  # 0.01 m for rounding
MAX_YAW_RAD = {"easy": 0.0, "medium": 0.0, "hard": 0.35}
GOAL_DISTANCE_M = {"easy": (3.5, 6.0), "medium": (4.0, 6.0), "hard": (4.5, 6.0)}


@dataclass(frozen=True)
class GeneratedScene:
    """One written course.

    Attributes:
        path: The scene file.
        attempt: The sub-seed that was written (0: the first draw).
        reachable: The route check found the goal (False: written with expect "unreachable").
        route_steps: Steps of the route check's plan (MAX_ROUTE_STEPS when none was found).
    """

    path: Path
    attempt: int
    reachable: bool
    route_steps: int


# --------------------------------------------------------------------------------------
# TOML writing


def format_float(value: float) -> str:
    """A TOML float rounded to :data:`FLOAT_DIGITS` decimals, always with a point."""
    value = round(float(value), FLOAT_DIGITS)
    if not math.isfinite(value):
        raise UsageError(f"cannot write the non-finite number {value!r} to a scene file")
    if value == 0.0:
        value = 0.0  # no "-0.0"
    text = f"{value:.{FLOAT_DIGITS}f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def format_value(value) -> str:
    """A TOML value: strings quoted (JSON escapes are valid TOML basic strings), ints,
    floats by :func:`format_float`, lists of those."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format_float(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    raise TypeError(f"cannot write a {type(value).__name__} ({value!r}) to a scene file")


def scene_toml(scene: dict, header: str = "") -> str:
    """The TOML text of a scene dict: top-level keys, then tables, then arrays of tables."""
    lines = [f"# {line}" for line in header.splitlines()]
    tables, arrays = [], []
    for key, value in scene.items():
        if isinstance(value, dict):
            tables.append((key, value))
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            arrays.append((key, value))
        else:
            lines.append(f"{key} = {format_value(value)}")
    for key, table in tables:
        lines += ["", f"[{key}]"] + [f"{k} = {format_value(v)}" for k, v in table.items()]
    for key, items in arrays:
        for item in items:
            lines += ["", f"[[{key}]]"] + [f"{k} = {format_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------
# Course content


def _mm(value: float) -> float:
    """Rounded to 1 mm (or 1 mrad), so that half-heights stay exact in the file."""
    return round(float(value), 3)


def _box(name: str, size, pos_xy, yaw: float = 0.0) -> dict:
    size = [_mm(s) for s in size]
    item = {
        "name": name,
        "shape": "box",
        "size": size,
        "pos": [_mm(pos_xy[0]), _mm(pos_xy[1]), 0.5 * size[2]],
    }
    if _mm(yaw):
        item["yaw"] = _mm(yaw)
    return item


def _post(name: str, radius: float, height: float, pos_xy) -> dict:
    height = _mm(height)
    return {
        "name": name,
        "shape": "cylinder",
        "radius": _mm(radius),
        "length": height,
        "pos": [_mm(pos_xy[0]), _mm(pos_xy[1]), 0.5 * height],
    }


def _items(difficulty: str, rng: np.random.Generator) -> list[str]:
    """The kinds of item on the course, in the order they are met."""
    if difficulty == "easy":
        return [str(rng.choice(["post", "box"])) for _ in range(int(rng.integers(2, 4)))]
    if difficulty == "medium":
        items = ["bar", "passage"] + ["post"] * int(rng.integers(1, 3))
    else:
        items = ["bar", "bar", "passage"] + ["post"] * int(rng.integers(2, 4))
    order = rng.permutation(len(items))
    return [items[i] for i in order]


def _lateral(rng: np.random.Generator, line_y: float, spread: float) -> float:
    return line_y + float(rng.uniform(-spread, spread))


def _draw_course(difficulty: str, rng: np.random.Generator) -> tuple[dict, list[dict]]:
    """Goal table and obstacle tables of one random course."""
    distance = _mm(rng.uniform(*GOAL_DISTANCE_M[difficulty]))
    goal_y = _mm(rng.uniform(-0.3, 0.3))
    goal = {"pose": [distance, goal_y, 0.0], "velocity": VELOCITY_MPS}
    kinds = _items(difficulty, rng)
    x0, x1 = FIRST_X_M, distance - LAST_MARGIN_M
    pitch = (x1 - x0) / len(kinds)
    max_yaw = MAX_YAW_RAD[difficulty]
    obstacles: list[dict] = []
    counts = {"bar": 0, "post": 0, "box": 0}
    for i, kind in enumerate(kinds):
        x = x0 + (i + 0.5) * pitch + float(rng.uniform(-0.15, 0.15)) * pitch
        line_y = goal_y * x / distance  # the straight line from start to goal
        yaw = float(rng.uniform(-max_yaw, max_yaw)) if max_yaw else 0.0
        if kind == "bar":
            counts["bar"] += 1
            size = (
                rng.uniform(*BAR_DEPTH_M),
                rng.uniform(*BAR_LENGTH_M),
                rng.uniform(*BAR_HEIGHT_M),
            )
            pos = (x, _lateral(rng, line_y, 0.15))
            obstacles.append(_box(f"bar_{counts['bar']}", size, pos, yaw))
        elif kind == "passage":
            width = float(rng.uniform(*PASSAGE_WIDTH_M[difficulty]))
            depth = float(rng.uniform(0.2, 0.4))
            length = float(rng.uniform(0.8, 1.2))
            height = float(rng.uniform(0.6, 1.0))
            centre = np.array([x, _lateral(rng, line_y, 0.15)])
            across = np.array([-math.sin(yaw), math.cos(yaw)])  # the passage's own y axis
            offset = 0.5 * (width + length)
            for side, sign in (("left", 1.0), ("right", -1.0)):
                pos = centre + sign * offset * across
                obstacles.append(_box(f"passage_{side}", (depth, length, height), pos, yaw))
        elif kind == "post":
            counts["post"] += 1
            pos = (x, _lateral(rng, line_y, 0.3))
            radius, height = rng.uniform(0.08, 0.14), rng.uniform(1.0, 1.5)
            obstacles.append(_post(f"post_{counts['post']}", radius, height, pos))
        else:
            counts["box"] += 1
            size = (rng.uniform(0.2, 0.45), rng.uniform(0.2, 0.5), rng.uniform(0.6, 1.2))
            obstacles.append(_box(f"box_{counts['box']}", size, (x, _lateral(rng, line_y, 0.3))))
    return goal, obstacles


# --------------------------------------------------------------------------------------
# Checks


def start_feet(start) -> tuple:
    """The feet's sole frames at the start: start + R(yaw) (0, +-0.095) m."""
    from planner.footstep_plan import Foothold

    c, s = math.cos(start.yaw), math.sin(start.yaw)
    feet = {}
    for foot, sign in (("left", 1.0), ("right", -1.0)):
        dx, dy = SOLE_OFFSET_M[0], sign * SOLE_OFFSET_M[1]
        feet[foot] = Foothold(
            foot, start.x + c * dx - s * dy, start.y + s * dx + c * dy, 0.0, start.yaw
        )
    return feet["left"], feet["right"]


def first_swing_foot(start, goal) -> str:
    """The episode's first swing foot (the rule of `sim.episode`): towards the goal's side."""
    c, s = math.cos(start.yaw), math.sin(start.yaw)
    dx, dy = goal.x - start.x, goal.y - start.y
    lateral = -s * dx + c * dy
    dyaw = math.remainder(goal.yaw - start.yaw, 2 * math.pi)
    if abs(lateral) > 0.05:
        return "left" if lateral > 0 else "right"
    if abs(dyaw) > 0.05:
        return "left" if dyaw > 0 else "right"
    return "left"


def route_steps(scene, max_steps: int = MAX_ROUTE_STEPS) -> int | None:
    """Steps of the deterministic A* planner's first plan to the goal, as an episode's
    first planning makes it (module docstring); None when it finds none."""
    return route_check(scene, max_steps)[0]


def route_check(scene, max_steps: int = MAX_ROUTE_STEPS) -> tuple[int | None, str]:
    """(:func:`route_steps`, the plan's reason): "unreachable" when the search proved the
    goal cut off, "limit" when it ran out of its bound first."""
    from planner.astar_footsteps import AStarConfig, AStarFootsteps

    planner = AStarFootsteps(scene.obstacles, config=AStarConfig(deterministic=True))
    left, right = start_feet(scene.start)
    feet = {"left": left, "right": right}
    swing = first_swing_foot(scene.start, scene.goal)
    stance = "right" if swing == "left" else "left"
    plan = planner.plan(feet[stance], feet[swing], scene.goal, max_steps)
    return (len(plan.footholds) if plan.reached_goal else None), plan.reason


def keep_out_rectangles(scene) -> list[np.ndarray]:
    """The rectangles around start and goal that no obstacle may overlap. # [(4, 2)]"""
    from scenes.footprint import rectangle_corners

    return [rectangle_corners((p.x, p.y), p.yaw, *KEEP_OUT_M) for p in (scene.start, scene.goal)]


def _clear_of_start_and_goal(scene) -> bool:
    areas = keep_out_rectangles(scene)
    return not any(o.footprint_overlaps(a) for o in scene.obstacles for a in areas)


# --------------------------------------------------------------------------------------
# Entry points


def scene_name(difficulty: str, seed: int, index: int) -> str:
    return f"gen_{difficulty}_{seed}_{index}"


def generate_scene_text(difficulty: str, seed: int, index: int) -> tuple[str, int, int | None]:
    """The file text of course ``index`` of ``seed``: (text, attempt, route steps or None)."""
    from scenes import parse_scene

    if difficulty not in DIFFICULTIES:
        raise UsageError(f"unknown difficulty {difficulty!r}; valid: {list(DIFFICULTIES)}")
    name = scene_name(difficulty, seed, index)
    proven = last_failed = None  # (data, attempt) of the last failed route checks
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([seed, index, attempt])
        goal, obstacles = _draw_course(difficulty, rng)
        data = {
            "name": name,
            "description": f"generated {difficulty} course (seed {seed}, course {index}, "
            f"attempt {attempt})",
            "seed": seed,
            "start": {"pose": [0.0, 0.0, 0.0]},
            "goal": goal,
            "obstacles": obstacles,
        }
        header = f"Generated by `lola generate --seed {seed} --difficulty {difficulty}`."
        text = scene_toml(data, header)
        scene = parse_scene(tomllib.loads(text), source=f"{name}.toml", folder=Path("."))
        if not _clear_of_start_and_goal(scene):
            continue
        steps, reason = route_check(scene)
        if steps is not None:
            return text, attempt, steps
        last_failed = (data, attempt)
        if reason == "unreachable":
            proven = (data, attempt)
    # every attempt failed: keep the last one that the search proved unreachable (one whose
    # search only ran out would end `search_limit`, not `unreachable`), else the last, marked
    data, attempt = proven or last_failed or (data, attempt)
    data["goal"] = {**data["goal"], "expect": "unreachable"}
    return scene_toml(data, header), attempt, None


def generate(
    seed: int, difficulty: str, count: int, out_dir: Path, progress: bool = False
) -> list[GeneratedScene]:
    """Write ``count`` courses into ``out_dir`` (module docstring) and read each back."""
    from tqdm import tqdm

    from scenes import SceneError, load_scene

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for k in tqdm(range(count), desc="generate", disable=not progress, leave=False):
        text, attempt, steps = generate_scene_text(difficulty, seed, k)
        path = out_dir / f"{scene_name(difficulty, seed, k)}.toml"
        path.write_text(text)
        try:
            load_scene(path)
        except SceneError as err:
            raise SceneError(
                f"generated scene {path} does not load (a generator bug): {err}"
            ) from err
        written.append(GeneratedScene(path, attempt, steps is not None, steps or MAX_ROUTE_STEPS))
    return written


def add_generate_parser(sub) -> None:
    p = sub.add_parser("generate", help="write random obstacle courses as scene files")
    p.add_argument("--seed", type=non_negative_int, required=True, help="random seed")
    p.add_argument(
        "--difficulty",
        choices=DIFFICULTIES,
        default="medium",
        help="easy: posts/boxes to walk around; medium: a bar to step over, a passage "
        "<= 0.8 m, posts; hard: more of them, closer, yawed (default medium)",
    )
    p.add_argument("--count", type=positive_int, default=1, help="number of courses (default 1)")
    p.add_argument("--out", required=True, help="folder for the scene files")
    p.set_defaults(func=cmd_generate)


def cmd_generate(args: argparse.Namespace) -> int:
    written = generate(args.seed, args.difficulty, args.count, Path(args.out), progress=True)
    for g in written:
        state = f"route of {g.route_steps} steps" if g.reachable else 'expect = "unreachable"'
        print(f"wrote {g.path} (attempt {g.attempt}, {state})")
    return 0
