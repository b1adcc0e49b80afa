"""Compose a MuJoCo model of a scene: floor, obstacles and Lola at its start pose.

Built with `dm_control.mjcf`: the robot file is attached to an arena, which prefixes the
robot's names with `lola/`. The rest of the project names geoms without that prefix
(`SceneModel.geom_name`). The composed model keeps the robot's qpos layout exactly:
qpos[0:7] is the free joint of the upper body `torso`, qpos[7:] the 24 joints in order.
Obstacles are mocap bodies (static unless the episode moves them), one geom each, named as
in the scene file.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from robot.model import (
    HOME_KEY,
    LOLA_XML,
    ROOT_BODY,
    ROOT_JOINT,
    home_qpos,
    home_sole_midpoint,
    load_model,
)
from scenes import Obstacle, Scene, SceneError
from scenes.orientation import obstacle_quat_wxyz, quat_mul_wxyz, yaw_quat_wxyz

ROBOT_PREFIX = "lola/"
FLOOR_GEOM = "floor"
OBSTACLE_RGBA = (0.95, 0.55, 0.15, 1.0)
#: Walkable obstacles (platforms, stairs): stone grey, to tell them from what to avoid.
WALKABLE_RGBA = (0.62, 0.64, 0.70, 1.0)
OFFSCREEN_SIZE = (1920, 1080)
#: The sky: a gradient skybox texture (visual only: no body, geom or physics parameter), from
#: light blue at the zenith (rgb1) to a pale haze at the nadir (rgb2), hidden below the
#: horizon by the floor. 64 px a cube face: it compiles in about a millisecond.
SKY_TEXTURE = "sky"
SKY_RGB_ZENITH = (0.62, 0.76, 0.92)
SKY_RGB_NADIR = (0.93, 0.95, 0.97)


def _add_obstacle(arena: mjcf.RootElement, obstacle: Obstacle) -> None:
    body = arena.worldbody.add("body", name=obstacle.name, mocap=True)
    rgba = WALKABLE_RGBA if obstacle.walkable else OBSTACLE_RGBA
    common = dict(name=obstacle.name, rgba=rgba, group=0)
    if obstacle.shape == "mesh":
        # Vertices are given in world coordinates already (scaled, yawed, translated).
        verts = obstacle.vertices_world()
        arena.asset.add(
            "mesh",
            name=f"{obstacle.name}_mesh",
            vertex=verts.reshape(-1),
            face=np.asarray(obstacle.faces()).reshape(-1),
        )
        body.add("geom", type="mesh", mesh=f"{obstacle.name}_mesh", **common)
        return
    body.pos = list(obstacle.pos)
    body.quat = list(obstacle_quat_wxyz(obstacle))
    if obstacle.shape == "box":
        size = [s / 2.0 for s in obstacle.size]
    elif obstacle.shape == "sphere":
        size = [obstacle.radius]
    else:  # cylinder, capsule: radius and half-length
        size = [obstacle.radius, obstacle.length / 2.0]
    body.add("geom", type=obstacle.shape, size=size, **common)


def _arena(scene: Scene) -> mjcf.RootElement:
    arena = mjcf.RootElement(model=scene.name)
    arena.visual.quality.offsamples = 0
    getattr(arena.visual, "global").offwidth = OFFSCREEN_SIZE[0]
    getattr(arena.visual, "global").offheight = OFFSCREEN_SIZE[1]
    arena.visual.headlight.ambient = [0.45, 0.45, 0.45]
    arena.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    arena.visual.map.znear = 0.01
    arena.asset.add(
        "texture",
        name=SKY_TEXTURE,
        type="skybox",
        builtin="gradient",
        rgb1=list(SKY_RGB_ZENITH),
        rgb2=list(SKY_RGB_NADIR),
        width=64,
        height=6 * 64,
    )
    arena.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width=256,
        height=256,
        rgb1=[0.32, 0.36, 0.40],
        rgb2=[0.26, 0.29, 0.33],
    )
    arena.asset.add("material", name="grid", texture="grid", texrepeat=[1, 1], texuniform=True)
    arena.worldbody.add(
        "geom",
        name=FLOOR_GEOM,
        type="plane",
        size=[0, 0, 0.05],
        material="grid",
        condim=3,
        friction=[1.0, 0.005, 0.0001],
    )
    arena.worldbody.add(
        "light",
        name="sun",
        pos=[0, 0, 6],
        dir=[0.2, 0.3, -1],
        directional=True,
        diffuse=[0.6, 0.6, 0.6],
        castshadow=False,
    )
    return arena


@dataclass
class SceneModel:
    """A compiled scene and the maps between its names and the project's names."""

    scene: Scene
    model: mujoco.MjModel
    qpos_start: np.ndarray  # (nq,) home posture at the scene's start pose
    robot_geom_ids: np.ndarray  # ids of the robot's collision geoms
    obstacle_geom_ids: np.ndarray  # ids of the obstacles' geoms (scene order)
    floor_geom_id: int
    ctrl_home: np.ndarray  # (nu,) actuator targets holding `home`
    act_home: np.ndarray  # (na,) motor states at rest in `home`

    def geom_name(self, geom_id: int) -> str:
        """A geom's name as in `lola.xml` or the scene file (no attachment prefix)."""
        name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom_id) or f"geom_{geom_id}"
        return name.removeprefix(ROBOT_PREFIX)

    def robot_id(self, kind: mujoco.mjtObj, name: str) -> int:
        """Id of a robot element (body, site, joint, ...) by its name in `lola.xml`."""
        idx = mujoco.mj_name2id(self.model, kind, ROBOT_PREFIX + name)
        if idx < 0:
            raise KeyError(
                f"robot has no {kind.name.removeprefix('mjOBJ_').lower()} named '{name}'"
            )
        return idx


def start_qpos(scene: Scene) -> np.ndarray:
    """The robot's `home` posture placed at the scene's start pose (qpos layout of lola.xml).

    The start pose is the point midway between the soles: the root is placed so that this
    point lands on it, and turned about it by the start yaw.
    """
    q = home_qpos()
    mid = home_sole_midpoint()
    c, s = np.cos(scene.start.yaw), np.sin(scene.start.yaw)
    x0, y0 = q[0] - mid[0], q[1] - mid[1]
    q[0] = scene.start.x + c * x0 - s * y0
    q[1] = scene.start.y + s * x0 + c * y0
    q[3:7] = quat_mul_wxyz(yaw_quat_wxyz(scene.start.yaw), q[3:7])
    return q


def build_mjcf(scene: Scene) -> mjcf.RootElement:
    """The scene as an `mjcf.RootElement` (floor, lights, obstacles, robot)."""
    arena = _arena(scene)
    robot = mjcf.from_path(str(LOLA_XML))
    root = robot.worldbody.body[ROOT_BODY]
    root.freejoint.remove()
    root.pos = [0.0, 0.0, 0.0]
    for key in list(robot.keyframe.key):
        key.remove()
    frame = arena.attach(robot)
    frame.add("freejoint", name=ROOT_JOINT)
    q = start_qpos(scene)
    frame.pos = list(q[:3])
    frame.quat = list(q[3:7])
    robot_geoms = {g.name for g in robot.find_all("geom") if g.name}
    for obstacle in scene.obstacles:
        if obstacle.name in robot_geoms:
            raise SceneError(
                f"{scene.path or scene.name}: obstacle name '{obstacle.name}' is taken by a robot "
                f"geom; robot geom names: {sorted(robot_geoms)}"
            )
        _add_obstacle(arena, obstacle)
    return arena


def compile_scene(scene: Scene) -> SceneModel:
    """Compile a scene to a MuJoCo model with Lola standing in `home` at the start pose."""
    arena = build_mjcf(scene)
    try:
        model = mujoco.MjModel.from_xml_string(arena.to_xml_string(), arena.get_assets())
    except ValueError as err:
        raise SceneError(
            f"{scene.path or scene.name}: MuJoCo cannot compile the scene: {err}"
        ) from err
    robot_model = load_model()
    key = mujoco.mj_name2id(robot_model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
    qpos = start_qpos(scene)
    robot_geoms = []
    obstacle_names = {o.name: i for i, o in enumerate(scene.obstacles)}
    obstacle_ids = [0] * len(scene.obstacles)
    floor = -1
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name.startswith(ROBOT_PREFIX) and model.geom_contype[g] | model.geom_conaffinity[g]:
            robot_geoms.append(g)
        elif name in obstacle_names:
            obstacle_ids[obstacle_names[name]] = g
        elif name == FLOOR_GEOM:
            floor = g
    return SceneModel(
        scene=scene,
        model=model,
        qpos_start=qpos,
        robot_geom_ids=np.array(robot_geoms, dtype=int),
        obstacle_geom_ids=np.array(obstacle_ids, dtype=int),
        floor_geom_id=floor,
        ctrl_home=robot_model.key_ctrl[key].copy(),
        act_home=robot_model.key_act[key].copy(),
    )


def reset(sm: SceneModel, data: mujoco.MjData) -> None:
    """Put the robot in `home` at the start pose, actuators holding it, at rest."""
    mujoco.mj_resetData(sm.model, data)
    data.qpos[:] = sm.qpos_start
    data.ctrl[:] = sm.ctrl_home
    data.act[:] = sm.act_home
    mujoco.mj_forward(sm.model, data)


class ObstacleMotion:
    """Drives a scene's moving obstacles (``Obstacle.velocity``) at constant velocity.

    Obstacles are mocap bodies, so MuJoCo does not integrate them: :meth:`move` puts every
    moving obstacle's mocap body at ``pos + v t`` (for a mesh, whose body sits at the origin
    with world vertices, at ``v t``) and tells the given collision models (anything with
    ``set_obstacle_pose(name, pos, yaw)``, e.g. ``robot.collision_model.CollisionModel``)
    the same pose. :meth:`snapshot` gives the obstacles as they stand at a time, for the
    planner and the prediction (no extrapolation of the motion). Static obstacles are never
    touched; with no moving obstacle :attr:`active` is False and both are cheap no-ops.
    """

    def __init__(self, sm: SceneModel, data: mujoco.MjData) -> None:
        """Read the mocap bodies' positions at t = 0 from `data` (after :func:`reset`)."""
        self.obstacles = sm.scene.obstacles
        self.moving = tuple(o for o in self.obstacles if o.moving)
        model = sm.model
        ids = [
            int(model.body_mocapid[model.geom_bodyid[sm.obstacle_geom_ids[k]]])
            for k, o in enumerate(self.obstacles)
            if o.moving
        ]
        self.mocap_ids = np.array(ids, dtype=int)
        self.base = np.array(data.mocap_pos[self.mocap_ids]).reshape(-1, 3)  # (m, 3) [m]
        self.velocity = np.array([[*o.velocity, 0.0] for o in self.moving]).reshape(-1, 3)

    @property
    def active(self) -> bool:
        """Whether the scene has a moving obstacle."""
        return bool(self.moving)

    def move(self, data: mujoco.MjData, t_s: float, collision_models=()) -> None:
        """Put the moving obstacles where they are at sim time `t_s` [s]: MuJoCo's mocap
        bodies (geometry follows at the next `mj_step`/`mj_forward`) and `collision_models`."""
        if not self.moving:
            return
        data.mocap_pos[self.mocap_ids] = self.base + self.velocity * t_s
        for model in collision_models:
            if model is None:
                continue
            for o in self.moving:
                model.set_obstacle_pose(o.name, o.pos_at(t_s), o.yaw)

    def snapshot(self, t_s: float) -> tuple[Obstacle, ...]:
        """All obstacles (scene order) as they stand at sim time `t_s` [s]."""
        return tuple(o.at_time(t_s) for o in self.obstacles)
