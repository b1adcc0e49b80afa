"""The episode's video: the tracking camera's frames with the plan drawn in and a caption.

Every frame shows the goal and the footholds planned for the step that is executing (the
planning unit's horizon, `sim.plan_decorations`: drawn into the picture only, never into the
model) and, in its top-left corner, the sim time, the step's index and its verdict
(`sim.video_caption`). `sim.step_execution.run_ticks` asks for a frame every 1 /
`VIDEO_FPS` s of sim time; the episode tells the video about every step before its ticks.
"""

from __future__ import annotations

import mujoco
import numpy as np

from planner.walking_pattern import StepPattern
from robot.model import TRACKING_CAMERA
from scenes import Pose2D
from sim.plan_decorations import PlanDecorations
from sim.render import SceneRenderer
from sim.video_caption import caption_text, draw_caption, step_verdict


class EpisodeVideo:
    """Renders the video's frames (`render`) for the step announced last (`start_step`)."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int) -> None:
        self.renderer = SceneRenderer(model, width=width, height=height)
        self.decorations = PlanDecorations()
        self.step_index: int | None = None
        self.verdict = "standing"

    def start_step(
        self, plan, pattern: StepPattern, goal: Pose2D, steps: list[dict], goal_z_m: float = 0.0
    ) -> None:
        """The step about to execute: the planning unit's StepPlan `plan` and its `pattern`,
        the `goal` it walks to (on the surface `goal_z_m` [m] high), and summary.json's step
        records so far (`steps`; a walking step's own record is the last of them)."""
        record = None if plan.is_stop else steps[-1]
        self.step_index = None if record is None else record["index"]
        self.verdict = step_verdict(record, plan.footsteps.reason if plan.is_stop else "")
        footholds = tuple(s.foothold for s in pattern.steps)
        self.decorations = PlanDecorations(goal, footholds, goal_z_m)

    def caption(self, t_s: float) -> str:
        """The caption of a frame at sim time `t_s` [s]."""
        return caption_text(t_s, self.step_index, self.verdict)

    def render(self, data: mujoco.MjData, camera: str = TRACKING_CAMERA) -> np.ndarray:
        """A frame (h, w, 3) uint8 of `camera` with the plan and the caption drawn in."""
        frame = self.renderer.render(data, camera=camera, decorations=self.decorations)
        return draw_caption(frame, self.caption(float(data.time)))

    def close(self) -> None:
        self.renderer.close()
