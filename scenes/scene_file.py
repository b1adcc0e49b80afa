"""Scene files: load and validate the TOML description of an obstacle course.

A scene file is a contract that other tools write, so every key is checked and every error
is a :class:`SceneError` naming the file, the key path and the valid alternatives::

    name = "paper_simulation"      # optional; default: the file's stem; no "/", not . or ..
    description = "one line"        # optional
    seed = 0                        # optional int >= 0 (a command line --seed overrides it)
    [start]                         # x, y of every pose, obstacles' pos: within +-1000 m
    pose = [0.0, 0.0, 0.0]          # x [m], y [m], yaw [rad] of the point between the feet
    [goal]
    pose = [4.0, 0.0, 0.0]          # x [m], y [m], yaw [rad]
    velocity = 0.3                  # desired mean speed [m/s], in (0, 2]
    [walking]                       # optional
    step_time = [0.7, 1.2]          # T_step,min, T_step,max [s]; 0 < min <= max <= 5
    [[obstacles]]
    name = "bar"                    # optional; default "obstacle_<index>"; no "/", not floor|world
    shape = "box"                   # box | cylinder | sphere | capsule | mesh
    size = [0.1, 1.0, 0.12]         # box: full extents x, y, z [m]
    pos = [1.6, 0.0, 0.06]          # centre [m]
    yaw = 0.0                       # [rad], optional
    velocity = [0.0, 0.0]           # optional [vx, vy] [m/s], |v| <= 2; moves from t = 0
    walkable = false                # optional, a static box only: its top can be stood on
    [[obstacles]]
    shape = "stairs"                # a flight of walkable boxes (scenes.stairs)
    steps = 4                       # rises, 1 .. 100; the last one's top is the landing
    rise = 0.14                     # [m], in (0, 0.5]
    run = 0.30                      # tread depth [m]
    width = 1.2                     # [m]
    landing = 1.0                   # optional landing depth [m]
    pos = [1.0, 0.0, 0.0]           # bottom step's front edge centre on the floor [m]
    yaw = 0.0                       # direction of ascent [rad], optional
    [[footsteps]]                   # optional explicit footsteps
    foot = "left"                   # left | right
    pose = [0.3, 0.1, 0.0]          # x [m], y [m], yaw [rad]
    clearance = 0.05                # optional swing clearance [m], in [0, 0.5]
    [[pushes]]                      # optional external pushes
    time = 2.0                      # start [s], >= 0
    force = [50.0, 0.0, 0.0]        # [N], each component within +-2000
    duration = 0.1                  # [s], in (0, 5]
    [model_error]                   # optional
    upper_body_mass_scale = 1.0     # in [0.5, 2.0]
    [[commands]]                    # optional changes of the goal or speed during the walk
    time = 5.0                      # sim time [s], >= 0; applied before the next step's plan
    goal = [4.0, 1.0, 0.5]          # optional new goal x [m], y [m], yaw [rad]
    velocity = 0.2                  # optional new desired mean speed [m/s], in (0, 2]

Cylinders and capsules take ``radius`` and ``length`` [m] and an optional ``axis``; spheres
take ``radius``; meshes take ``file`` (relative to the scene file, inside its folder) and an
optional ``scale``. See :class:`Obstacle` for the frames.
"""

from __future__ import annotations

import pathlib
import tomllib

from scenes.exceptions import SceneError
from scenes.model import Scene
from scenes.parser import SceneParser


def parse_scene(data: dict, *, source: str, folder: pathlib.Path) -> Scene:
    """Validate a scene given as a dict (as ``tomllib`` returns it).

    Args:
        data: The scene's keys, see the module docstring.
        source: Where the dict came from, used in error messages; its stem is the default
            scene name.
        folder: Folder that mesh file names are relative to and must stay inside.

    Returns:
        The scene, with ``path`` None.

    Raises:
        SceneError: The dict is not a valid scene.
    """
    return SceneParser(source, pathlib.Path(folder)).scene(
        data, default_name=pathlib.PurePath(source).stem or source, path=None
    )


def load_scene(path: str | pathlib.Path) -> Scene:
    """Read and validate a scene file.

    Args:
        path: The TOML file.

    Returns:
        The scene, with ``path`` the file's absolute, resolved path.

    Raises:
        SceneError: The file does not exist, is not UTF-8 TOML, or is not a valid scene.
    """
    path = pathlib.Path(path)
    source = str(path)
    if not path.exists():
        raise SceneError("scene file does not exist", source)
    if not path.is_file():
        raise SceneError("not a file", source)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise SceneError(f"cannot read the file: {err}", source) from err
    if not raw.strip():
        raise SceneError("scene file is empty; it needs at least [start] and [goal]", source)
    if b"\x00" in raw:
        raise SceneError("not a text file (contains NUL bytes); expected UTF-8 TOML", source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise SceneError(f"not UTF-8 text: {err}", source) from err
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"TOML syntax error: {err}", source) from err
    resolved = path.resolve()
    parser = SceneParser(source, resolved.parent)
    return parser.scene(data, default_name=path.stem, path=resolved)


def scenes_dir() -> pathlib.Path:
    """The folder of the ``scenes`` package, where the shipped ``.toml`` scenes live."""
    return pathlib.Path(__file__).resolve().parent


def list_scenes() -> list[pathlib.Path]:
    """The shipped scene files, sorted."""
    return sorted(scenes_dir().glob("*.toml"))


def resolve_scene(arg: str) -> pathlib.Path:
    """Turn a command line argument into a scene file path.

    Args:
        arg: A path to an existing file, or the name (file stem) of a shipped scene.

    Raises:
        SceneError: Neither; the message lists the shipped scene names.
    """
    path = pathlib.Path(arg)
    if path.is_file():
        return path
    for candidate in list_scenes():
        if candidate.stem == arg:
            return candidate
    available = [p.stem for p in list_scenes()]
    raise SceneError(
        f"{arg!r} is neither an existing file nor a scene name in {scenes_dir()}; "
        f"available scene names: {available}"
    )
