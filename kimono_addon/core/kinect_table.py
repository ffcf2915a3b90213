"""A Kinect v2 recording as a table: joint positions (and orientations) per timestamp.

The table is a CSV file with a header row. Columns (any order; extra columns are ignored):

- ``time``: seconds (any origin; rows in any order; irregular spacing is fine);
- ``<Joint>.x``, ``<Joint>.y``, ``<Joint>.z``: the joint's position in Kinect camera space, in
  metres (x to the sensor's left, y up, z from the sensor towards the person), for any of the 25
  ``JointType`` names (``SpineBase`` ... ``ThumbRight``);
- optional ``<Joint>.qw``, ``<Joint>.qx``, ``<Joint>.qy``, ``<Joint>.qz``: the joint's
  ``JointOrientation`` (the bone ending at the joint, y along it);
- optional ``<Joint>.state``: ``TrackingState`` (0 not tracked, 1 inferred, 2 tracked); a row
  with state 0 counts as missing for that joint.

An empty cell, ``nan`` or a not-tracked state is a missing sample: broken tracking is *held*
(the joint keeps its last good value; before its first good sample, the first good one), never
passed on as NaN. The held samples are then resampled at the scene's frame rate: positions
linearly, orientations by normalised linear interpolation on the shorter arc.
"""
import csv
import io

import numpy as np

from . import quaternion
from .joints import KINECT_JOINTS
from .limits import read_text
from .retarget import swing_onto

JOINT_TYPES = KINECT_JOINTS  # the 25 JointType names, in the SDK's order

# The bone starting at each joint, as the child joint it points to (Kinect's own hierarchy).
BONE_CHILD = {
    "SpineBase": "SpineMid", "SpineMid": "SpineShoulder", "SpineShoulder": "Neck", "Neck": "Head",
    "ShoulderLeft": "ElbowLeft", "ElbowLeft": "WristLeft", "WristLeft": "HandLeft",
    "ShoulderRight": "ElbowRight", "ElbowRight": "WristRight", "WristRight": "HandRight",
    "HipLeft": "KneeLeft", "KneeLeft": "AnkleLeft", "AnkleLeft": "FootLeft",
    "HipRight": "KneeRight", "KneeRight": "AnkleRight", "AnkleRight": "FootRight",
}

# Kinect camera space (x sensor's left = the person's right, y up, z towards the person, who
# faces -z) to Blender's world with the person facing -Y, their left at +X, Z up.
KINECT_TO_BLENDER = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])


class KinectTableError(ValueError):
    pass


MAX_POSITION = 1e3  # metres from the sensor: a sample farther than this is broken tracking
MAX_TIME = 1e7  # seconds: a time beyond this (four months) is not a recording's timestamp
MAX_FRAMES = 100_000  # about an hour at 24 fps


class Recording:
    """Samples of one recording: ``times`` (n,), ``positions`` joint -> (n, 3), ``orientations``
    joint -> (n, 4) ``wxyz`` where the table has them. Missing samples are NaN until ``held``."""

    def __init__(self, times, positions, orientations, source="table"):
        self.times, self.positions, self.orientations, self.source = times, positions, orientations, source

    @property
    def joints(self):
        return tuple(j for j in JOINT_TYPES if j in self.positions)


def read_csv(path):
    text = read_text(path, KinectTableError, "text table")
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as error:
        raise KinectTableError(f"{path}: not a readable CSV table ({error})") from None
    if not rows:
        raise KinectTableError(f"{path}: empty table")
    return parse_rows(rows[0], rows[1:], path)


def parse_rows(header, rows, source="table"):
    header = [h.strip() for h in header]
    index = {name: i for i, name in enumerate(header)}
    if "time" not in index:
        raise KinectTableError(f"{source}: no 'time' column (columns: {', '.join(header[:8])}...)")
    width = len(header)
    table = np.full((len(rows), width), np.nan)
    for r, row in enumerate(rows):  # parsing only; the per-frame work below is vectorised
        for c, cell in enumerate(row[:width]):
            cell = cell.strip()
            if cell:
                try:
                    table[r, c] = float(cell)
                except ValueError:
                    raise KinectTableError(f"{source}: row {r + 2}, column {header[c]!r}: not a number: {cell!r}") from None
    times = table[:, index["time"]]
    far = np.abs(times) > MAX_TIME
    if np.any(far):
        row = int(np.flatnonzero(far)[0])
        raise KinectTableError(f"{source}: row {row + 2}: time {times[row]:g} is not a time in seconds "
                               f"(at most {MAX_TIME:g})")
    keep = np.isfinite(times)
    table, times = table[keep], times[keep]
    order = np.argsort(times, kind="stable")
    table, times = table[order], times[order]
    positions, orientations = {}, {}
    for joint in JOINT_TYPES:
        axes = [f"{joint}.{a}" for a in "xyz"]
        if not all(a in index for a in axes):
            continue
        values = table[:, [index[a] for a in axes]]
        values[np.any(np.abs(values) > MAX_POSITION, axis=1)] = np.nan  # absurdly far: broken tracking
        quat_cols = [f"{joint}.q{a}" for a in "wxyz"]
        quat = table[:, [index[a] for a in quat_cols]] if all(a in index for a in quat_cols) else None
        if quat is not None:
            with np.errstate(invalid="ignore", over="ignore"):
                quat[~(np.linalg.norm(quat, axis=1) > 1e-6)] = np.nan  # a zero (or NaN) orientation: missing
        if f"{joint}.state" in index:
            lost = table[:, index[f"{joint}.state"]] == 0
            values[lost] = np.nan
            if quat is not None:
                quat[lost] = np.nan
        positions[joint] = values
        if quat is not None:
            orientations[joint] = quat
    if not positions:
        raise KinectTableError(f"{source}: no joint columns: expected e.g. ShoulderRight.x, ShoulderRight.y, ShoulderRight.z")
    if len(times) < 1:
        raise KinectTableError(f"{source}: no row with a time")
    return Recording(times, positions, orientations, source)


def hold(values, what="a joint"):
    """Missing rows (any NaN or inf) take the last good row; leading ones the first good row.

    Returns (held values, mask of rows that were missing). All-missing columns raise, naming
    ``what``."""
    values = np.array(values, dtype=float)
    bad = ~np.all(np.isfinite(values), axis=-1)
    if bad.all():
        raise KinectTableError(f"{what} has no good sample at all")
    idx = np.where(~bad, np.arange(len(values)), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(~bad))
    idx[:first] = first
    return values[idx], bad


def ranges_text(numbers, most=8):
    """Sorted whole numbers as ranges, for a warning: ``[3, 4, 5, 9]`` -> ``"3-5, 9"``."""
    numbers = sorted({int(n) for n in numbers})
    out, start = [], numbers[0]
    for previous, current in zip(numbers, numbers[1:] + [None]):
        if current != previous + 1:
            out.append(f"{start}" if start == previous else f"{start}-{previous}")
            start = current
    return ", ".join(out[:most]) + (" ..." if len(out) > most else "")


def resample(recording, fps, start_time=None):
    """Frame times and joint samples at ``fps``: positions (frames, 3) and orientations
    (frames, 4), missing samples held first. Frame k is at ``start_time + k / fps``."""
    times = recording.times
    source = getattr(recording, "source", "table")
    start = times[0] if start_time is None else start_time
    span = times[-1] - start
    if not (fps > 0 and np.isfinite(fps)):
        raise KinectTableError(f"{source}: the frame rate must be positive, got {fps}")
    if span * fps + 1 > MAX_FRAMES:
        raise KinectTableError(f"{source}: the times span {span:g} s, {span * fps + 1:,.0f} frames at {fps:g} fps; at most "
                               f"{MAX_FRAMES:,} (is a time mistyped?)")
    count = int(np.floor(span * fps + 1e-9)) + 1
    frame_times = start + np.arange(max(count, 1)) / fps
    positions = {}
    recording.held = {}  # joint -> the table's rows (1-based, after the header) that were held
    for joint, values in recording.positions.items():
        held, missing = hold(values, f"{source}: joint {joint}")
        if missing.any():
            recording.held[joint] = (np.flatnonzero(missing) + 2).tolist()
        positions[joint] = np.stack([np.interp(frame_times, times, held[:, a]) for a in range(3)], axis=-1)
    orientations = {}
    for joint, values in recording.orientations.items():
        held, missing = hold(values, f"{source}: joint {joint}'s orientation")
        if missing.any():
            recording.held.setdefault(joint, [])
            recording.held[joint] = sorted(set(recording.held[joint]) | set((np.flatnonzero(missing) + 2).tolist()))
        held = held / np.linalg.norm(held, axis=-1, keepdims=True)
        signs = np.concatenate([[1.0], np.cumprod(np.where(np.sum(held[1:] * held[:-1], -1) < 0, -1.0, 1.0))])
        held = held * signs[:, None]
        q = np.stack([np.interp(frame_times, times, held[:, a]) for a in range(4)], axis=-1)
        orientations[joint] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return frame_times, positions, orientations


def bone_directions(positions, to_blender=True):
    """Role (the bone's head joint) -> unit direction per frame (frames, 3), in Blender's axes."""
    directions = {}
    for head, tail in BONE_CHILD.items():
        if head in positions and tail in positions:
            d = positions[tail] - positions[head]
            if to_blender:
                d = d @ KINECT_TO_BLENDER.T
            length = np.linalg.norm(d, axis=-1, keepdims=True)
            if np.any(length < 1e-9):
                # Two joints on top of each other: hold the last usable direction.
                d = np.where(length < 1e-9, np.nan, d)
                d, _ = hold(d, f"the bone from {head} to {tail} (the two joints are at the same place in every row)")
                length = np.linalg.norm(d, axis=-1, keepdims=True)
            directions[head] = d / length
    return directions


def bone_frames(positions, orientations, to_blender=True):
    """Role -> world frames (frames, 3, 3) of the bones whose child joint has orientations: the
    child's ``JointOrientation`` (the bone ending at it, y along it) in Blender's axes, turned by
    the shortest rotation so that its y axis is the direction between the two joints' positions."""
    directions = bone_directions(positions, to_blender)
    frames = {}
    for head, direction in directions.items():
        child = BONE_CHILD[head]
        if child not in orientations:
            continue
        m = quaternion.to_matrix(orientations[child])
        if to_blender:
            m = KINECT_TO_BLENDER @ m
        frames[head] = swing_onto(m, direction)
    return frames
