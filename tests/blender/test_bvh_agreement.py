"""The BVH pre-check (kimono_addon.core.bvh_motion) against Blender's own importer, file by file:
a clip the pre-check passes is imported (from the mended copy where it made one) with the frame
count the pre-check gave; a clip the importer reads as it is, the pre-check passes; where they
part, it is one of the few refusals of the add-on's own listed here, each with its reason."""
import os

import addon_utils
import bpy
import pytest

from kimono_addon.blender import compat
from kimono_addon.blender.pipeline import motion
from kimono_addon.blender.pipeline.errors import PipelineError
from kimono_addon.core import bvh_motion

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CMU_01_01 = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")
pytestmark = pytest.mark.skipif(not os.path.isfile(CMU_01_01), reason="the CMU 01_01 clip is not in this checkout")
FRAMES = 5  # of the sample clip: tiny files keep the imports quick


def _sample():
    """The sample clip's hierarchy lines, its Frame Time line and its first FRAMES motion lines."""
    with open(CMU_01_01, encoding="utf-8") as handle:
        lines = handle.read().splitlines()
    at = lines.index("MOTION")
    return lines[:at], lines[at + 2], lines[at + 3:at + 3 + FRAMES]


def _clip(head=None, motion_line="MOTION", frames_line=f"Frames: {FRAMES}", time_line=None, rows=None, end="\n"):
    sample_head, sample_time, sample_rows = _sample()
    lines = (sample_head if head is None else head) + [motion_line, frames_line,
                                                        sample_time if time_line is None else time_line]
    return (end.join(lines + (sample_rows if rows is None else rows)) + end).encode()


def _renamed(old, new):
    return [line.replace(f"JOINT {old}", f"JOINT {new}") for line in _sample()[0]]


def _rows(change):
    return [change(i, row) for i, row in enumerate(_sample()[2])]


def _value(row, index, value):
    words = row.split()
    words[index] = value
    return " ".join(words)


def _lower_keywords():
    words = ("HIERARCHY", "ROOT", "JOINT", "OFFSET", "CHANNELS", "End Site")
    head = _sample()[0]
    for word in words:
        head = [line.replace(word, word.lower()) for line in head]
    return _clip(head=head, motion_line="motion", frames_line=f"frames: {FRAMES}",
                 time_line=_sample()[1].replace("Frame Time", "FRAME TIME"))


def _two_rotations():
    head = _sample()[0]
    at = next(i for i, line in enumerate(head) if "CHANNELS 3" in line)
    head = head[:at] + [head[at].replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 2 Zrotation Yrotation")] \
        + head[at + 1:]
    return _clip(head=head)


def _offset(value):
    head = _sample()[0]
    at = next(i for i, line in enumerate(head) if line.strip().startswith("OFFSET") and i > 4)
    return _clip(head=head[:at] + ["\t\tOFFSET " + value] + head[at + 1:])


# name: (the file, what the pre-check does, whether Blender's importer reads the file as it is)
READ, MENDED, REFUSED, STRICTER = "read", "mended", "refused", "stricter"
VARIANTS = {
    "sample": (lambda: _clip(), READ),
    "one line more than Frames": (lambda: _clip(frames_line=f"Frames: {FRAMES - 1}"), READ),
    "one line fewer than Frames": (lambda: _clip(frames_line=f"Frames: {FRAMES + 1}"), READ),
    "Frames: 0 and data": (lambda: _clip(frames_line="Frames: 0"), READ),
    "a tab in Frame Time": (lambda: _clip(time_line=_sample()[1].replace(" ", "\t")), READ),
    "two spaces in Frame Time": (lambda: _clip(time_line=_sample()[1].replace(" ", "  ")), READ),
    "lower-case motion": (lambda: _clip(motion_line="motion"), READ),
    "lower-case keywords": (_lower_keywords, READ),
    "joints named MOTION...": (lambda: _clip(head=[line.replace("JOINT LeftUpLeg", "JOINT MOTION") for line in
                                                   _renamed("LHipJoint", "MOTIONCapture")]), READ),
    "a joint name outside ASCII": (lambda: _clip(head=_renamed("LHipJoint", "Hüfte")), READ),
    "CRLF line ends": (lambda: _clip(end="\r\n"), READ),
    "CR line ends": (lambda: _clip(end="\r"), READ),
    "a value more on each line": (lambda: _clip(rows=_rows(lambda i, row: row + " 0")), READ),
    "Frames line without its colon": (lambda: _clip(frames_line=f"Frames {FRAMES}"), READ),
    "Frame Time line run together": (lambda: _clip(time_line=_sample()[1].replace("Frame Time", "FrameTime")), READ),
    "values not finite, held": (lambda: _clip(rows=_rows(lambda i, row: _value(row, 7, "nan") if i == 2 else row)), READ),
    "a byte-order mark": (lambda: b"\xef\xbb\xbf" + _clip(), MENDED),
    "a Frames count past Blender's frames": (lambda: _clip(frames_line="Frames: 99999999999"), MENDED),
    "a line one value short": (lambda: _clip(rows=_rows(lambda i, row: row.rsplit(" ", 1)[0] if i == 3 else row)), REFUSED),
    "empty": (lambda: b"", REFUSED),
    "no MOTION": (lambda: ("\n".join(_sample()[0]) + "\n").encode(), REFUSED),
    "cut in the hierarchy": (lambda: _clip()[:900], REFUSED),
    "no motion lines": (lambda: _clip(frames_line="Frames: 0", rows=[]), REFUSED),
    "a word in the values": (lambda: _clip(rows=_rows(lambda i, row: _value(row, 4, "x") if i == 1 else row)), REFUSED),
    "Frames: x": (lambda: _clip(frames_line="Frames: x"), REFUSED),
    "Frame Time: x": (lambda: _clip(time_line="Frame Time: x"), REFUSED),
    "two rotation channels": (_two_rotations, REFUSED),
    "an OFFSET not finite": (lambda: _offset("nan 0 0"), REFUSED),
    "an OFFSET of two numbers": (lambda: _offset("1 0"), REFUSED),
    "End without Site": (lambda: _clip(head=[line.replace("End Site", "End") for line in _sample()[0]]), REFUSED),
    "MOTION without its header": (lambda: ("\n".join(_sample()[0] + ["MOTION", "Frames: 1"]) + "\n").encode(), REFUSED),
    # The add-on's own refusals of what the importer reads into something that cannot be played:
    # every key at one frame, keys running backwards, an armature with nothing that moves.
    "Frame Time: 0": (lambda: _clip(time_line="Frame Time: 0"), STRICTER),
    "a negative Frame Time": (lambda: _clip(time_line="Frame Time: -0.01"), STRICTER),
    "no channels": (lambda: b"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 0\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
                    b"MOTION\nFrames: 2\nFrame Time: 0.04\n0\n0\n", STRICTER),
}


def _frames_of(armature):
    curves = compat.action_fcurves(armature.animation_data) if armature.animation_data else None
    assert curves, f"{armature.name} has no motion"
    counts = {len(curve.keyframe_points) for curve in curves}
    assert len(counts) == 1, counts
    return counts.pop()


def _blender_reads(path):
    """The frames Blender's importer makes of the file as it is, in a fresh empty scene, or None
    when it cannot read it."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    addon_utils.enable("io_anim_bvh", default_set=False)
    try:
        bpy.ops.import_anim.bvh(filepath=str(path), use_fps_scale=True, update_scene_fps=False,
                                update_scene_duration=True, rotate_mode="QUATERNION")
    except (RuntimeError, ValueError, IndexError, KeyError):
        return None
    armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if not armatures:
        return None
    return _frames_of(armatures[0]) if armatures[0].animation_data and compat.action_fcurves(
        armatures[0].animation_data) else 0


@pytest.mark.parametrize("name", list(VARIANTS))
def test_the_pre_check_passes_what_blenders_importer_reads(name, tmp_path):
    make, kind = VARIANTS[name]
    path = tmp_path / "clip.bvh"
    path.write_bytes(make())
    try:
        clip = bvh_motion.check(motion._read_bvh(str(path)), str(path))
    except (bvh_motion.BvhError, PipelineError) as error:
        clip, refusal = None, str(error)
    read_as_it_is = _blender_reads(path)
    if clip is None:
        assert "\n" not in refusal and refusal.startswith(str(path)), refusal
        assert kind in (REFUSED, STRICTER), f"refused: {refusal}"
        # What the add-on refuses, the importer cannot read either, but for its listed own refusals.
        assert (read_as_it_is is None) == (kind == REFUSED), read_as_it_is
        return
    assert kind in (READ, MENDED), f"passed, frames {clip.frames}, warnings {clip.warnings}"
    # What the pre-check passes, the importer reads (the mended copy where it made one), with the
    # pre-check's frame count: in the pipeline, in a fresh empty scene.
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    armature = motion.import_bvh(str(path), 1.0)
    assert _frames_of(armature) == clip.frames
    if kind == READ:
        assert read_as_it_is == clip.frames  # the lines found, as the importer counts them
    else:  # mended: imported from the pre-check's copy, which the importer reads where the file is not
        assert clip.changed and read_as_it_is is None


def test_the_warnings_say_which_count_is_used(tmp_path, capsys):
    path = tmp_path / "longer.bvh"
    path.write_bytes(_clip(frames_line=f"Frames: {FRAMES - 1}"))
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    armature = motion.import_bvh(str(path), 1.0)
    warning = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert warning == [f"warning: {path}: 'Frames: {FRAMES - 1}' but {FRAMES} motion lines: the {FRAMES} lines found "
                       "are used, as Blender's importer does"]
    assert _frames_of(armature) == FRAMES and path.read_bytes() == _clip(frames_line=f"Frames: {FRAMES - 1}")
    assert bpy.context.scene.frame_end >= 1 + FRAMES  # the scene is made long enough for the lines found


def test_names_outside_ascii_need_a_utf8_locale(tmp_path, monkeypatch):
    # Blender's importer opens the file in the system's encoding: outside UTF-8, a name would be misread.
    path = tmp_path / "names.bvh"
    path.write_bytes(_clip(head=_renamed("LHipJoint", "Hüfte")))
    monkeypatch.setattr(motion.locale, "getpreferredencoding", lambda do_setlocale=True: "ANSI_X3.4-1968")
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    with pytest.raises(PipelineError, match="UTF-8 locale"):
        motion.import_bvh(str(path), 1.0)
    path.write_bytes(_clip())
    assert motion.import_bvh(str(path), 1.0).type == "ARMATURE"
