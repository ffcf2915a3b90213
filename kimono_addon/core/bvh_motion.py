"""A BVH clip checked before Blender's importer sees it, read the way that importer reads it
(``io_anim_bvh/import_bvh.py``, the same from Blender 4.2 to 5.3): lines split at any
whitespace, keywords in any case, the two lines after ``MOTION`` taken as ``Frames:`` and
``Frame Time:`` by their place, and every later line one frame. A clip it passes, the importer
reads; one it refuses is one line saying why, where the importer would end in a traceback.

What the importer reads but a file says otherwise (a ``Frames:`` count that is not the number of
motion lines, a header line it skips, values beyond a frame's channels) is a warning saying what
is used. What it cannot read but is easily mended (a UTF-8 byte-order mark) is mended in the text
to import. Values that are not finite or absurdly large (a broken capture frame) are held at the
channel's last good value, as the Kinect reader holds them (with its ``hold``). Pure numpy."""
import itertools
import math
import re
from dataclasses import dataclass

import numpy as np

from .kinect_table import KinectTableError, hold, ranges_text

ABSURD = 1e5  # degrees or length units per channel value: no joint turns or moves this far
MAX_FRAME_TIME = 60.0  # seconds per frame: a clip's frame time beyond it is a mistyped number
MAX_DURATION = 86_400.0  # seconds, one day: past it the importer's scene length overflows Blender's frame numbers
_LINE_BREAK = re.compile(r"\r\n|\r|\n")  # where Python's text files (so the importer) end a line: not \f or \x85
_ROTATIONS = {"xrotation", "yrotation", "zrotation"}


class BvhError(ValueError):
    """A clip that cannot be played: one line naming the file and what is wrong."""


@dataclass(frozen=True)
class Clip:
    """What the check found: ``text`` to give the importer (the file's own when ``changed`` is
    false, else a mended copy), the ``frames`` the importer makes of it (its motion lines), the
    ``channels`` of its HIERARCHY, and ``warnings`` (one line each)."""
    text: str
    frames: int
    channels: int
    warnings: tuple
    changed: bool


def _word(text, size=24):
    """A word of the file for a message: quoted, escaped, cut short."""
    return repr(text if len(text) <= size else text[:size] + "...")


def check(text, source="<bvh>"):
    """The ``Clip`` of a BVH file's text, or a ``BvhError`` saying why the importer cannot play it."""
    changed = text.startswith("\ufeff")
    if changed:  # the importer takes the mark as part of the word HIERARCHY and refuses the file
        text = text[1:]
    raw = _LINE_BREAK.split(text)
    lines = [(index, words) for index, words in ((i, line.split()) for i, line in enumerate(raw)) if words]
    channels, motion = _hierarchy(lines, source)
    if motion + 2 >= len(lines):
        raise BvhError(f"{source}: the MOTION section ends before its 'Frames:' and 'Frame Time:' lines")
    warnings = []
    data = lines[motion + 3:]
    frames = len(data)
    declared = _frames_line(lines[motion + 1], source)
    frame_time = _frame_time_line(lines[motion + 2], source)
    if frames == 0:
        raise BvhError(f"{source}: the clip has no frames")
    if declared is None:
        warnings.append(f"{source}: line {lines[motion + 1][0] + 1} is not 'Frames: N' (Blender's importer skips it): "
                        f"the {frames} motion lines found are used")
    elif declared != frames:
        warnings.append(f"{source}: 'Frames: {_word(lines[motion + 1][1][1])[1:-1]}' but {frames} motion lines: "
                        f"the {frames} lines found are used, as Blender's importer does")
    if frame_time is None:
        warnings.append(f"{source}: line {lines[motion + 2][0] + 1} is not 'Frame Time: T' (Blender's importer skips "
                        "it): one frame of the clip is played per frame of the scene")
    elif frames * frame_time > MAX_DURATION:
        raise BvhError(f"{source}: {frames} frames of {frame_time:g} s last more than a day: "
                       "the Frame Time or the clip is broken")
    values, longer = _values(data, channels, source)
    if longer:
        warnings.append(f"{source}: {len(longer)} motion lines have more values than the {channels} channels "
                        f"(lines {ranges_text([data[k][0] + 1 for k in longer])}): the extra values are ignored, "
                        "as Blender's importer does")
    bad = ~np.isfinite(values) | (np.abs(values) > ABSURD)
    held_rows = {}
    if bad.any():
        held = np.where(bad, np.nan, values)
        for column in np.flatnonzero(bad.any(axis=0)):
            try:
                held[:, column] = hold(held[:, column:column + 1])[0][:, 0]
            except KinectTableError:  # no good value in the whole channel: its rest value
                held[:, column] = 0.0
        bad_frames = np.flatnonzero(bad.any(axis=1))
        held_rows = {int(k): " ".join(map(repr, held[k].tolist())) for k in bad_frames}
        warnings.append(f"{source}: {int(bad.sum())} values that are not finite or absurdly large held at the last good "
                        f"value, in frames {ranges_text(bad_frames + 1)}")
    if changed or declared != frames or held_rows:
        # The copy keeps the file's lines but a right Frames count (the importer sizes the scene by
        # it) and the held frames; the Frame Time line stays as it is, so it is read as before.
        body = [held_rows.get(k, raw[index]) for k, (index, _) in enumerate(data)]
        text = "\n".join(raw[:lines[motion][0]] + ["MOTION", f"Frames: {frames}", raw[lines[motion + 2][0]]]
                         + body) + "\n"
        changed = True
    return Clip(text, frames, channels, tuple(warnings), changed)


def check_and_hold(text, source="<bvh>"):
    """``(text to import, message)``: ``check``'s text and its warnings in one line ("" when none)."""
    clip = check(text, source)
    return clip.text, "; ".join(clip.warnings)


def _hierarchy(lines, source):
    """``(channels, index of the MOTION line)`` of the non-empty ``lines`` ((line index, words)),
    walked as the importer walks them: a ROOT or JOINT line, then its '{', OFFSET and CHANNELS
    lines by their place; an End Site, then its '{' and OFFSET; a '}' closes one."""
    if not lines or lines[0][1][0].lower() != "hierarchy":
        raise BvhError(f"{source}: not a BVH file (it must start with HIERARCHY)")
    open_joints = [None]  # as the importer keeps them: None above a root and for an End Site
    channels = 0
    at = 0
    while at < len(lines) - 1:  # the importer never takes the last line for a MOTION line
        index, words = lines[at]
        where = f"{source}: line {index + 1}"
        key = words[0].lower()
        if key in ("root", "joint"):
            if len(words) < 2:
                raise BvhError(f"{where}: {words[0]} without a name")
            name = "_".join(words[1:])  # the importer's name for a name with spaces
            if not open_joints:
                raise BvhError(f"{where}: joint {_word(name)} is outside the HIERARCHY's braces")
            _expect(lines, at + 1, "{", 1, source, name)
            _offset(lines, at + 2, source, name)
            names = _expect(lines, at + 3, "channels", 2, source, name)[2:]
            rotations = [w for w in names if w.lower() in _ROTATIONS]
            if rotations and sorted(w.lower() for w in rotations) != sorted(_ROTATIONS):
                raise BvhError(f"{source}: line {lines[at + 3][0] + 1}: joint {_word(name)} has the rotation channels "
                               f"{', '.join(rotations)}: Blender's importer reads none or all three of X, Y and Z")
            channels += len(names)
            open_joints.append(name)
            at += 4
            continue
        if key == "end":
            if len(words) < 2:
                raise BvhError(f"{where}: 'End' without 'Site'")
            if words[1].lower() == "site":
                if not open_joints or open_joints[-1] is None:
                    raise BvhError(f"{where}: an End Site outside a joint")
                _expect(lines, at + 1, "{", 1, source, "End Site")
                _offset(lines, at + 2, source, "End Site")
                open_joints.append(None)
                at += 3
                continue
        if len(words) == 1 and words[0] == "}":
            if not open_joints:
                raise BvhError(f"{where}: a '}}' that closes nothing")
            open_joints.pop()
        if len(words) == 1 and key == "motion":
            if channels == 0:
                raise BvhError(f"{source}: its HIERARCHY has no CHANNELS (nothing in it moves)")
            return channels, at
        at += 1
    raise BvhError(f"{source}: no MOTION section (a line 'MOTION' before the frames)")


def _expect(lines, at, keyword, size, source, name):
    """The words of line ``at``, which must start with ``keyword`` and have ``size`` words or more."""
    if at >= len(lines):
        raise BvhError(f"{source}: the file ends inside {_word(name)}")
    index, words = lines[at]
    if words[0].lower() != keyword or len(words) < size:
        wanted = {"{": "'{'", "channels": "CHANNELS N and the channels' names", "offset": "OFFSET X Y Z"}[keyword]
        raise BvhError(f"{source}: line {index + 1} of {_word(name)} must be {wanted}, got {_word(' '.join(words), 40)}")
    return words


def _offset(lines, at, source, name):
    words = _expect(lines, at, "offset", 4, source, name)
    try:
        offset = [float(w) for w in words[1:4]]
    except ValueError:
        offset = [math.nan]
    if not all(math.isfinite(v) and abs(v) <= ABSURD for v in offset):
        raise BvhError(f"{source}: line {lines[at][0] + 1}: the OFFSET of {_word(name)} must be three finite numbers "
                       f"within ±{ABSURD:g}, got {_word(' '.join(words[1:4]), 40)}")


def _frames_line(line, source):
    """The count of a 'Frames: N' line, None when the line is not one (the importer skips it)."""
    index, words = line
    if len(words) != 2 or words[0].lower() != "frames:":
        return None
    try:
        return int(words[1])  # as the importer reads it (Python's int: a sign, digits, underscores)
    except ValueError:
        raise BvhError(f"{source}: line {index + 1}: Frames must be a whole number, got {_word(words[1])}") from None


def _frame_time_line(line, source):
    """The seconds of a 'Frame Time: T' line, None when the line is not one (the importer skips it)."""
    index, words = line
    if len(words) != 3 or words[0].lower() != "frame" or words[1].lower() != "time:":
        return None
    try:
        seconds = float(words[2])
    except ValueError:
        seconds = math.nan
    if not (0 < seconds <= MAX_FRAME_TIME):  # also not NaN
        raise BvhError(f"{source}: line {index + 1}: Frame Time must be a positive number of seconds up to "
                       f"{MAX_FRAME_TIME:g}, got {_word(words[2])}")
    return seconds


def _values(data, channels, source):
    """The (frames, channels) values of the motion lines, and the lines with more values than
    channels. A line with fewer values, or a word that is not a number, is refused: the importer
    would end in an IndexError or a ValueError."""
    sizes = np.fromiter((len(words) for _, words in data), dtype=np.int64, count=len(data))
    short = np.flatnonzero(sizes < channels)
    if short.size:
        index = data[short[0]][0]
        more = f"; {short.size} lines are short" if short.size > 1 else ""
        raise BvhError(f"{source}: line {index + 1} has {sizes[short[0]]} values for the {channels} channels of its "
                       f"HIERARCHY (truncated, or a value missing{more})")
    longer = np.flatnonzero(sizes > channels).tolist()
    rows = (words[:channels] for _, words in data) if longer else (words for _, words in data)
    try:
        return np.array(list(itertools.chain.from_iterable(rows)), dtype=float).reshape(len(data), channels), longer
    except ValueError:
        pass
    for index, words in data:  # only to name the first word that is not a number
        for word in words[:channels]:
            try:
                float(word)
            except ValueError:
                raise BvhError(f"{source}: line {index + 1}: {_word(word)} is not a number") from None
    raise BvhError(f"{source}: the MOTION section has something that is not a number")
