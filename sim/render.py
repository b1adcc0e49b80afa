"""Offscreen rendering of scenes (no window): pictures and videos.

Set `MUJOCO_GL=egl` before mujoco is imported (the `lola` command does); on a CPU-only
machine that is Mesa's software renderer. Shadows, reflections and multisampling are off,
which makes a frame about 7x cheaper there; the scene's gradient sky
(`sim.scene_builder.SKY_TEXTURE`) is drawn (about 1 ms a 640x480 frame).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from robot.model import TRACKING_CAMERA
from sim.exceptions import SimulationError
from sim.plan_decorations import PlanDecorations, draw_decorations
from sim.scene_builder import ROBOT_PREFIX

#: Geom groups drawn: 0 = floor and obstacles, 2 = the robot's visual geoms.
VISIBLE_GROUPS = (0, 2)


class SceneRenderer:
    """Renders RGB (and depth) images of a compiled scene from its cameras."""

    def __init__(self, model: mujoco.MjModel, width: int = 960, height: int = 720):
        max_w, max_h = model.vis.global_.offwidth, model.vis.global_.offheight
        if not (0 < width <= max_w and 0 < height <= max_h):
            raise SimulationError(
                f"image size {width}x{height} is outside 1x1 .. {max_w}x{max_h} "
                "(the scene's offscreen buffer)"
            )
        self.model = model
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        for g in VISIBLE_GROUPS:
            self._option.geomgroup[g] = 1

    def camera_names(self) -> list[str]:
        names = [
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_CAMERA, i)
            for i in range(self.model.ncam)
        ]
        return ["free"] + [n.removeprefix(ROBOT_PREFIX) for n in names]

    def check_camera(self, name: str) -> None:
        """Raise SimulationError unless `name` is one of :meth:`camera_names`."""
        cameras = self.camera_names()
        if name not in cameras:
            raise SimulationError(f"camera '{name}' does not exist; available cameras: {cameras}")

    def _camera(
        self, name: str, data: mujoco.MjData, decorations: PlanDecorations | None = None
    ) -> int | mujoco.MjvCamera:
        if name == "free":
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            # Look at the middle of the scene's extent (robot, obstacles, goal and planned
            # footholds) from the side.
            extra = np.zeros((0, 3)) if decorations is None else decorations.points_m()
            pts = np.vstack([data.xpos[1:], data.subtree_com[1:2], extra])
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            cam.lookat[:] = 0.5 * (lo + hi)
            cam.lookat[2] = 0.6
            cam.distance = max(3.0, 1.3 * float(np.linalg.norm(hi[:2] - lo[:2])))
            cam.azimuth, cam.elevation = -60.0, -25.0
            return cam
        for candidate in (name, ROBOT_PREFIX + name):
            idx = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, candidate)
            if idx >= 0:
                return idx
        raise SimulationError(
            f"camera '{name}' does not exist; available cameras: {self.camera_names()}"
        )

    def render(
        self,
        data: mujoco.MjData,
        camera: str = TRACKING_CAMERA,
        depth: bool = False,
        decorations: PlanDecorations | None = None,
    ) -> np.ndarray:
        """An RGB image (h, w, 3) uint8, or with `depth` a depth image (h, w) in [m];
        `decorations`: the goal and planned footholds drawn into it (`sim.plan_decorations`:
        in the picture only, not in the model)."""
        cam = self._camera(camera, data, decorations)
        self._renderer.update_scene(data, camera=cam, scene_option=self._option)
        if decorations is not None:
            draw_decorations(self._renderer.scene, decorations)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 1
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        if depth:
            self._renderer.enable_depth_rendering()
            img = self._renderer.render().copy()
            self._renderer.disable_depth_rendering()
            return img
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()


def save_png(image: np.ndarray, path: Path) -> None:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
