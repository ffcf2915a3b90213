"""The poses a garment's examples are made at, and their names. Pure numpy.

A joint's pose is its bone's local rotation (``w, x, y, z``), as the database stores it. In a
Blender bone's own space the bone points along +Y, so a rotation splits into a *swing* (where
the bone points: the shortest turn taking +Y to that direction) and a *twist* about the bone
(``swing_twist``). Simulate Examples takes poses as angles about one axis, as a grid of bone
directions (with optional twists), or as the armature's current pose or frames.
"""
import math

import numpy as np

from . import quaternion as qn
from .coverage import BONE_AXIS, bone_directions

MAX_POSES = 2000  # more examples than any garment needs; a typo in a grid step would ask for millions


class PoseSpecError(ValueError):
    """Poses that cannot be made: one line saying which and why."""


def about_axis(axis, degrees):
    """Rotations by each of ``degrees`` about ``axis`` (a 3-vector or ``"X"``, ``"Y"``, ``"Z"``)."""
    axis = _axis(axis)
    angles = [float(d) for d in degrees]
    if not angles:
        raise PoseSpecError("give at least one angle")
    bad = [d for d in angles if not math.isfinite(d) or abs(d) > 360.0]
    if bad:
        raise PoseSpecError(f"angles must be finite degrees within ±360, got {bad[0]}")
    _check_count(len(angles))
    return [tuple(qn.from_axis_angle(axis, math.radians(d))) for d in angles]


def swing_grid(step, max_swing=180.0, twists=(0.0,)):
    """Bone directions every ``step`` degrees over the sphere up to ``max_swing`` from rest (0:
    the rest direction itself), each with each of ``twists`` about the bone. Rings of equal
    swing, with as many directions on a ring as keep neighbours about ``step`` apart."""
    step, max_swing = float(step), float(max_swing)
    if not (math.isfinite(step) and 1.0 <= step <= 180.0):
        raise PoseSpecError(f"the grid step must be between 1 and 180 degrees, got {step}")
    if not (math.isfinite(max_swing) and 0.0 <= max_swing <= 180.0):
        raise PoseSpecError(f"the largest swing must be between 0 and 180 degrees, got {max_swing}")
    twists = [float(t) for t in twists] or [0.0]
    directions = []
    rings = int(math.floor(max_swing / step + 1e-9))
    for ring in range(rings + 1):
        swing = ring * step
        count = 1 if swing < 1e-9 or swing > 180.0 - 1e-9 else max(1, round(360.0 * math.sin(math.radians(swing)) / step))
        directions += [(swing, 360.0 * k / count) for k in range(count)]
    _check_count(len(directions) * len(twists))
    return [tuple(from_swing_twist(swing, azimuth, twist)) for swing, azimuth in directions for twist in twists]


def from_swing_twist(swing, azimuth, twist=0.0):
    """The rotation that twists by ``twist`` degrees about the bone, then swings it by ``swing``
    degrees towards ``azimuth``: degrees about the bone, from its local +X (0) towards +Z (90).
    The bone then points along ``(sin s cos a, cos s, sin s sin a)``."""
    a = math.radians(azimuth)
    towards = np.array([math.cos(a), 0.0, math.sin(a)])
    # The swing turns +Y towards ``towards`` about the axis perpendicular to both.
    swing_q = qn.from_axis_angle(np.cross(BONE_AXIS, towards) if swing else BONE_AXIS, math.radians(swing))
    twist_q = qn.from_axis_angle(BONE_AXIS, math.radians(twist))
    return qn.multiply(swing_q, twist_q)


def swing_twist(q):
    """(swing, twist) in degrees: how far the bone points from rest, and its turn about itself.
    ``q == swing * twist`` with the twist about the bone's +Y; twist in (-180, 180]."""
    q = qn.as_unit(q)
    w, y = float(q[0]), float(q[2])
    norm = math.hypot(w, y)
    if norm < 1e-12:  # a half-turn swing: any twist is as good
        twist = 0.0
    else:
        twist = math.degrees(2.0 * math.atan2(y, w))
        twist = (twist + 180.0) % 360.0 - 180.0
        if twist == -180.0:
            twist = 180.0
    swing = math.degrees(math.acos(max(-1.0, min(1.0, float(bone_directions(q)[0, 1])))))
    return swing, twist


REPEAT_DEG = 0.5  # poses closer than this are the same example: a cloth simulation cannot tell them apart


def distinct(rotations, tolerance_deg=REPEAT_DEG):
    """``(kept, repeated)``: ``rotations`` (w, x, y, z) in order without those within
    ``tolerance_deg`` of one kept before (frames where the joint does not move), and how many
    were left out."""
    kept = []
    for rotation in rotations:
        q = qn.as_unit(rotation)
        if kept:
            turns = np.degrees(qn.angle(qn.multiply(qn.conjugate(np.array(kept)), q)))
            if turns.min() < tolerance_deg:
                continue
        kept.append(q)
    return [tuple(float(v) for v in q) for q in kept], len(rotations) - len(kept)


def example_name(joint, rotation, taken=()):
    """A name for ``joint``'s example at ``rotation``: ``ShoulderLeft_s45_d90`` (swing 45°
    towards azimuth 90°), ``_t30`` when twisted; ``_2``, ``_3``... when taken. At most 63 bytes,
    the longest name Blender keeps."""
    swing, twist = swing_twist(rotation)
    direction = bone_directions(rotation)[0]
    azimuth = round(math.degrees(math.atan2(direction[2], direction[0]))) % 360 if swing > 0.5 else 0
    parts = ([f"s{swing:.0f}"] + ([f"d{azimuth}"] if swing > 0.5 else [])
             + ([f"t{twist:.0f}"] if abs(twist) >= 0.5 else []))
    base = f"{joint[:40]}_{'_'.join(parts)}"
    name, n = base, 1
    while name in taken:
        n += 1
        name = f"{base}_{n}"
    return name


def _axis(axis):
    if isinstance(axis, str):
        named = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
        if axis.upper() not in named:
            raise PoseSpecError(f"the axis must be X, Y or Z, got {axis!r}")
        return np.array(named[axis.upper()])
    axis = np.asarray(axis, dtype=float)
    if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
        raise PoseSpecError(f"the axis must be three finite numbers, not all 0, got {axis.tolist()}")
    return axis / np.linalg.norm(axis)


def _check_count(count):
    if count > MAX_POSES:
        raise PoseSpecError(f"{count} poses asked for; at most {MAX_POSES} in one go")
