"""The video's caption: the verdict read from a step's record, the text, and where it is drawn."""

from __future__ import annotations

import numpy as np
import pytest

from sim.video_caption import (
    CAPTION_MARGIN_PX,
    caption_text,
    draw_caption,
    step_verdict,
)


@pytest.mark.parametrize(
    "record, stop_reason, verdict",
    [
        ({"index": 3, "feasible_ref": False, "feasible_opt": True}, "", "feasible"),
        ({"index": 3, "feasible_ref": True, "feasible_opt": False}, "", "infeasible"),
        ({"index": 3, "target": [0.3, 0.1, 0.0, 0.0]}, "", "not predicted"),
        (None, "goal", "standing (goal)"),
        (None, "no_feasible_step", "standing (no_feasible_step)"),
        (None, "", "standing"),
    ],
)
def test_the_verdict_comes_from_the_record(record, stop_reason, verdict):
    assert step_verdict(record, stop_reason) == verdict


def test_the_caption_names_time_step_and_verdict():
    assert caption_text(12.3456, 7, "feasible") == "t  12.35 s   step 7   feasible"
    assert caption_text(0.0, None, "standing (goal)") == "t   0.00 s   step -   standing (goal)"


def test_the_caption_is_drawn_in_the_top_left_corner_only():
    frame = np.full((120, 320, 3), 128, np.uint8)
    out = draw_caption(frame, caption_text(1.5, 2, "infeasible"))
    assert out.shape == frame.shape and out.dtype == np.uint8
    assert (frame == 128).all(), "the input frame is left as it was"
    changed = np.argwhere((out != frame).any(axis=2))
    rows, cols = changed[:, 0], changed[:, 1]
    assert rows.min() == cols.min() == CAPTION_MARGIN_PX
    assert rows.max() < 50 and cols.max() < 320
    corner = out[CAPTION_MARGIN_PX : rows.max(), CAPTION_MARGIN_PX : cols.max()]
    assert (corner.max(axis=2) > 200).sum() > 100, "white text on the box"
    assert (corner.max(axis=2) < 70).sum() > 500, "a dark box behind it"
    assert (out[60:] == 128).all() and (out[:, cols.max() + 1 :] == 128).all()
