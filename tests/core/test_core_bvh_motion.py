"""BVH clips checked before Blender's importer, read as it reads them (kimono_addon.core.bvh_motion);
tests/blender/test_bvh_agreement.py runs the same kinds of file through the importer itself."""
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


def clip(rows, frames=None, frame_time="0.0333", head=HIERARCHY, header=None):
    frames = len(rows) if frames is None else frames
    body = "\n".join(" ".join(map(str, r)) for r in rows)
    header = f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n" if header is None else header
    return head + header + body + "\n"


ROWS = [[i + j for j in range(9)] for i in range(3)]


def values(text):
    """The motion lines of a checked clip's text, as numbers."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "motion") + 3
    return [list(map(float, line.split())) for line in lines[start:] if line.strip()]


def test_a_good_clip_is_left_as_it_is():
    text = clip([[0] * 9, [1] * 9])
    checked = bvh_motion.check(text)
    assert (checked.text, checked.frames, checked.channels, checked.warnings, checked.changed) == (text, 2, 9, (), False)
    assert bvh_motion.check_and_hold(text) == (text, "")


def test_bad_values_are_held_at_the_last_good_one_and_named():
    rows = [[0, 0, 0, 0, 0, 10, 5, 5, 5], [0, 0, 0, 0, 0, float("nan"), 6, 6, 6], [0, 0, 0, 0, 0, 1e300, 7, 7, 7],
            [0, 0, 0, 0, 0, 12, float("inf"), 8, 8]]
    text, message = bvh_motion.check_and_hold(clip(rows), "c.bvh")
    assert "c.bvh: 3 values" in message and "frames 2-4" in message
    held = values(text)
    assert [v[5] for v in held] == [10, 10, 10, 12] and [v[6] for v in held] == [5, 6, 7, 7]
    assert all(math.isfinite(x) for v in held for x in v)
    assert text.splitlines()[:-4] == clip(rows).splitlines()[:-4]  # the hierarchy and header kept as they were


@pytest.mark.parametrize("frames, words", [(2, "'Frames: 2' but 3 motion lines"), (4, "'Frames: 4' but 3 motion lines"),
                                           (0, "'Frames: 0' but 3 motion lines")])
def test_a_frames_count_that_is_not_the_lines_is_a_warning_and_the_lines_are_used(frames, words):
    checked = bvh_motion.check(clip(ROWS, frames=frames), "c.bvh")
    assert checked.frames == 3 and checked.changed
    assert len(checked.warnings) == 1 and words in checked.warnings[0] and "the 3 lines found are used" in checked.warnings[0]
    assert "Frames: 3\n" in checked.text and values(checked.text) == ROWS  # the importer sizes the scene by the count
    assert bvh_motion.check(checked.text).warnings == ()


@pytest.mark.parametrize("header", [
    "MOTION\nFrames: 3\nFrame\tTime:\t0.0333\n",
    "MOTION\nFrames:  3\nFrame  Time:  0.0333\n",
    "motion\nframes: 3\nFRAME TIME: 0.0333\n",
    " MOTION \r\nFrames: 3\r\nFrame Time: .0333\r\n",
])
def test_whitespace_and_case_as_the_importer_takes_them(header):
    checked = bvh_motion.check(clip(ROWS, header=header), "c.bvh")
    assert (checked.frames, checked.warnings, checked.changed) == (3, (), False)


def test_joints_whose_names_start_with_motion_and_lower_case_keywords():
    head = HIERARCHY.replace("JOINT Arm", "JOINT MOTIONCapture").replace("ROOT Hips", "root MOTION")
    head = head.replace("End Site", "end site").replace("CHANNELS 3", "channels 3").replace("OFFSET 1", "offset 1")
    checked = bvh_motion.check(clip(ROWS, head=head), "c.bvh")
    assert (checked.frames, checked.channels, checked.warnings) == (3, 9, ())


def test_a_byte_order_mark_is_mended_in_the_text_to_import():
    text = clip(ROWS)
    checked = bvh_motion.check("\ufeff" + text)
    assert checked.changed and checked.text == text and checked.warnings == ()


def test_header_lines_the_importer_skips_are_warnings():
    checked = bvh_motion.check(clip(ROWS, header="MOTION\nFrames 3\nFrameTime: 0.0333\n"), "c.bvh")
    assert checked.frames == 3
    assert "line 17 is not 'Frames: N'" in checked.warnings[0] and "line 18 is not 'Frame Time: T'" in checked.warnings[1]
    assert "Frames: 3\nFrameTime: 0.0333\n" in checked.text  # the Frame Time line kept: read as the importer read it


def test_values_beyond_the_channels_are_ignored_with_a_warning():
    rows = [r + [7] for r in ROWS]
    checked = bvh_motion.check(clip(rows), "c.bvh")
    assert checked.frames == 3 and "3 motion lines have more values than the 9 channels" in checked.warnings[0]
    assert "lines 19-21" in checked.warnings[0]


@pytest.mark.parametrize("text, words", [
    (HIERARCHY, "no MOTION section"),
    ("", "not a BVH file"),
    ("HIERARCHYX\n" + clip(ROWS)[10:], "not a BVH file"),
    (clip([], frames=0), "no frames"),
    (clip([[0] * 9, [0] * 8]), "line 20 has 8 values for the 9 channels"),
    (clip([[0] * 9, [0] * 8, [0] * 3]), "2 lines are short"),
    (clip([[0] * 9], frame_time="-1"), "Frame Time must be a positive"),
    (clip([[0] * 9], frame_time="0"), "Frame Time must be a positive"),
    (clip([[0] * 9], frame_time="nan"), "Frame Time must be a positive"),
    (clip([[0] * 9], frame_time="x"), "Frame Time must be a positive"),
    (clip([[0] * 9] * 3, frame_time="59"), None),
    (clip([[0] * 9] * 1500, frame_time="59"), "more than a day"),
    (clip(ROWS, frames="x"), "Frames must be a whole number, got 'x'"),
    (clip(ROWS, frames="9" * 5000), "Frames must be a whole number"),
    (clip([[0] * 8 + ["x"]]), "line 19: 'x' is not a number"),
    (HIERARCHY + "MOTION\nFrames: 1\n", "ends before its 'Frames:' and 'Frame Time:'"),
    ("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n", "no CHANNELS"),
    ("HIERARCHY\nROOT Hips\n{\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n", "must be OFFSET X Y Z, got '}'"),
    (clip(ROWS, head=HIERARCHY.replace("OFFSET 1 0 0", "OFFSET nan 0 0", 1)), "OFFSET of 'Arm' must be three finite"),
    (clip(ROWS, head=HIERARCHY.replace("OFFSET 1 0 0", "OFFSET 1 0", 1)), "must be OFFSET X Y Z"),
    (clip(ROWS, head=HIERARCHY.replace("Zrotation Yrotation Xrotation\n    End", "Zrotation Yrotation\n    End")),
     "none or all three"),
    (clip(ROWS, head=HIERARCHY.replace("End Site", "End")), "'End' without 'Site'"),
    (clip(ROWS, head=HIERARCHY.replace("ROOT Hips", "ROOT")), "ROOT without a name"),
    (clip(ROWS, head=HIERARCHY + "}\n}\n"), "closes nothing"),
    (clip(ROWS, head=HIERARCHY.replace("  JOINT Arm\n  {\n    OFFSET 1 0 0\n", "  JOINT Arm\n    OFFSET 1 0 0\n")),
     "must be '{'"),
])
def test_clips_that_cannot_be_played_are_one_clear_error(text, words):
    if words is None:  # the case beside a limit, which passes
        assert bvh_motion.check(text, "c.bvh").frames == 3
        return
    with pytest.raises(bvh_motion.BvhError, match="^c.bvh: ") as caught:
        bvh_motion.check(text, "c.bvh")
    assert words in str(caught.value) and "\n" not in str(caught.value)
