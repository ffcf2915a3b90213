"""The MOTION section of a BVH clip, checked before Blender's importer sees it: the frame count
matches the values, and values that are not finite or absurdly large (a broken capture frame)
are held at the channel's last good value, as the Kinect reader holds them (with its ``hold``).
Pure numpy."""
import re

import numpy as np

from .kinect_table import KinectTableError, hold, ranges_text

ABSURD = 1e5  # degrees or length units per channel value: no joint turns or moves this far


class BvhError(ValueError):
    """A clip that cannot be played: one line naming the file and what is wrong."""


def check_and_hold(text, source="<bvh>"):
    """(text to import, message): ``text`` with bad values held ("" message when none were),
    or a ``BvhError`` when the clip has no frames or its numbers do not fit its channels."""
    head, marker, motion = text.partition("MOTION")
    if not marker:
        raise BvhError(f"{source}: no MOTION section")
    channels = sum(int(n) for n in re.findall(r"CHANNELS\s+(\d+)", head))
    if channels == 0:
        raise BvhError(f"{source}: its HIERARCHY has no CHANNELS")
    match = re.match(r"\s*Frames:\s*(\d+)\s*Frame Time:\s*(\S+)\s*", motion)
    if match is None:
        raise BvhError(f"{source}: the MOTION section must start with 'Frames: N' and 'Frame Time: T'")
    frames = int(match.group(1))
    try:
        frame_time = float(match.group(2))
    except ValueError:
        frame_time = float("nan")
    if frames == 0:
        raise BvhError(f"{source}: the clip has no frames")
    if not (frame_time > 0 and np.isfinite(frame_time)):
        raise BvhError(f"{source}: Frame Time must be a positive number of seconds, got {match.group(2)!r}")
    body = motion[match.end():]
    try:
        values = np.array(body.split(), dtype=float)
    except ValueError:
        raise BvhError(f"{source}: the MOTION section has something that is not a number") from None
    if values.size != frames * channels:
        raise BvhError(f"{source}: {values.size} values for {frames} frames of {channels} channels "
                       f"(truncated or miscounted: {frames * channels} expected)")
    values = values.reshape(frames, channels)
    bad = ~np.isfinite(values) | (np.abs(values) > ABSURD)
    if not bad.any():
        return text, ""
    held = np.where(bad, np.nan, values)
    for column in np.flatnonzero(bad.any(axis=0)):
        try:
            held[:, column] = hold(held[:, column:column + 1])[0][:, 0]
        except KinectTableError:  # no good value in the whole channel: its rest value
            held[:, column] = 0.0
    bad_frames = np.flatnonzero(bad.any(axis=1)) + 1
    lines = "\n".join(" ".join(f"{v:.6g}" for v in row) for row in held)
    cleaned = f"{head}MOTION\nFrames: {frames}\nFrame Time: {match.group(2)}\n{lines}\n"
    return cleaned, (f"{source}: {int(bad.sum())} values that are not finite or absurdly large held at the last good "
                     f"value, in frames {ranges_text(bad_frames)}")
