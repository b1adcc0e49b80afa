"""Scene files: obstacle courses for the walking testbed.

The package hands on the names of its modules: the data model (:mod:`scenes.model`), obstacle
geometry (:mod:`scenes.geometry`), mesh loading (:mod:`scenes.mesh`), the valid ranges
(:mod:`scenes.limits`), the TOML parser (:mod:`scenes.parser`) and the entry points that find
and load scene files (:mod:`scenes.scene_file`, which also describes the format).
"""

from scenes.exceptions import SceneError
from scenes.mesh import load_mesh
from scenes.model import (
    FEET,
    SHAPES,
    Command,
    Footstep,
    ModelError,
    Obstacle,
    Pose2D,
    Push,
    Scene,
)
from scenes.scene_file import (
    list_scenes,
    load_scene,
    parse_scene,
    resolve_scene,
    scenes_dir,
)

__all__ = [
    "FEET",
    "SHAPES",
    "Command",
    "Footstep",
    "ModelError",
    "Obstacle",
    "Pose2D",
    "Push",
    "Scene",
    "SceneError",
    "list_scenes",
    "load_mesh",
    "load_scene",
    "parse_scene",
    "resolve_scene",
    "scenes_dir",
]
