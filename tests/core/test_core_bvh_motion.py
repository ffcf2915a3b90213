"""BVH motion checked and held before Blender's importer (kimono_addon.core.bvh_motion)."""
import math

import pytest

from kimono_addon.core import bvh_motion

HIERARCHY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Arm
  {
    OFFSET 1 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
"""


def clip(rows, frames=None, frame_time="0.0333"):
    frames = len(rows) if frames is None else frames
    body = "\n".join(" ".join(map(str, r)) for r in rows)
    return HIERARCHY + f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n" + body + "\n"


def test_a_good_clip_is_left_as_it_is():
    text = clip([[0] * 9, [1] * 9])
    assert bvh_motion.check_and_hold(text) == (text, "")


def test_bad_values_are_held_at_the_last_good_one_and_named():
    rows = [[0, 0, 0, 0, 0, 10, 5, 5, 5], [0, 0, 0, 0, 0, float("nan"), 6, 6, 6], [0, 0, 0, 0, 0, 1e300, 7, 7, 7],
            [0, 0, 0, 0, 0, 12, float("inf"), 8, 8]]
    text, message = bvh_motion.check_and_hold(clip(rows), "c.bvh")
    assert "c.bvh: 3 values" in message and "frames 2-4" in message
    values = [list(map(float, line.split())) for line in text.split("Frame Time: 0.0333\n")[1].splitlines()]
    assert [v[5] for v in values] == [10, 10, 10, 12] and [v[6] for v in values] == [5, 6, 7, 7]
    assert all(math.isfinite(x) for v in values for x in v)


@pytest.mark.parametrize("text, words", [
    (HIERARCHY, "no MOTION section"),
    (clip([], frames=0), "no frames"),
    (clip([[0] * 9, [0] * 5]), "values for 2 frames of 9 channels"),
    (clip([[0] * 9], frame_time="-1"), "Frame Time must be a positive"),
    (clip([[0] * 8 + ["x"]]), "not a number"),
    ("HIERARCHY\nROOT Hips\n{\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n", "no CHANNELS"),
])
def test_clips_that_cannot_be_played_are_one_clear_error(text, words):
    with pytest.raises(bvh_motion.BvhError, match=words):
        bvh_motion.check_and_hold(text, "c.bvh")
