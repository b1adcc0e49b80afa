"""The video's caption: sim time, the step's index and its verdict in a corner of a frame.

The verdict comes from the step's record in summary.json (`sim.step_planning`):
"feasible" or "infeasible" as the prediction judged the parameters executed
(`feasible_opt`: the optimised set, or in the heuristic mode the planner's set, which is
executed either way), "not predicted" when no prediction ran (`EpisodeOptions.optimizer`
None), and "standing (<reason>)" while a stop pattern runs (no step: at the goal, or why the
robot stopped, the footstep plan's reason).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

CAPTION_FONT_PX = 16
CAPTION_MARGIN_PX = 8  # from the frame's top-left corner to the caption's box
CAPTION_PAD_PX = 5  # from the box's edge to the text
CAPTION_BOX_RGBA = (0, 0, 0, 160)
CAPTION_TEXT_RGB = (255, 255, 255)


def step_verdict(record: dict | None, stop_reason: str = "") -> str:
    """The verdict of a walking step's `record` (None: a stop pattern, for `stop_reason`)."""
    if record is None:
        return f"standing ({stop_reason})" if stop_reason else "standing"
    feasible = record.get("feasible_opt")
    if feasible is None:
        return "not predicted"
    return "feasible" if feasible else "infeasible"


def caption_text(t_s: float, step_index: int | None, verdict: str) -> str:
    """One line: sim time `t_s` [s], the walking step's index (None: no step) and `verdict`."""
    step = "-" if step_index is None else str(step_index)
    return f"t {t_s:6.2f} s   step {step}   {verdict}"


@lru_cache(maxsize=4)
def _font(size_px: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size_px)


def draw_caption(image: np.ndarray, text: str) -> np.ndarray:
    """`image` (h, w, 3) uint8 with `text` on a dark translucent box in its top-left corner
    (a new array; the box is clipped at the frame's edges)."""
    from PIL import Image, ImageDraw

    frame = Image.fromarray(image)
    draw = ImageDraw.Draw(frame, "RGBA")
    font = _font(CAPTION_FONT_PX)
    x0 = y0 = CAPTION_MARGIN_PX
    text_xy = (x0 + CAPTION_PAD_PX, y0 + CAPTION_PAD_PX)
    _, _, right, bottom = draw.textbbox(text_xy, text, font=font)
    box = (x0, y0, right + CAPTION_PAD_PX, bottom + CAPTION_PAD_PX)
    draw.rectangle(box, fill=CAPTION_BOX_RGBA)
    draw.text(text_xy, text, fill=CAPTION_TEXT_RGB, font=font)
    return np.asarray(frame)
