"""Scene files: obstacle courses for the walking testbed."""

from scenes.exceptions import SceneError
from scenes.scene_file import (
    FEET,
    SHAPES,
    Command,
    Footstep,
    ModelError,
    Obstacle,
    Pose2D,
    Push,
    Scene,
    list_scenes,
    load_mesh,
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
