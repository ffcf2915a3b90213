"""Unit quaternions as numpy arrays in Blender's ``w, x, y, z`` order.

Every function accepts a single quaternion of shape (4,) or a stack of shape (..., 4).
"""
import math

import numpy as np

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


class QuaternionError(ValueError):
    """A quaternion that cannot stand for a rotation (zero length, NaN, wrong size)."""


def as_unit(q):
    """Return ``q`` scaled to unit length; F-curve interpolation leaves quaternions shorter."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise QuaternionError(f"a quaternion has 4 numbers (w, x, y, z), got shape {q.shape}")
    norm = np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    # One test covers both: a NaN or inf anywhere makes its norm fail ``>= 1e-12`` or be inf.
    if not (np.all(norm >= 1e-12) and np.all(norm < np.inf)):
        if not np.all(np.isfinite(q)):
            raise QuaternionError(f"quaternion {q.tolist()} is not finite")
        raise QuaternionError(f"quaternion {q.tolist()} has zero length")
    return q / norm


def conjugate(q):
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def multiply(a, b):
    """Hamilton product ``a * b`` (apply ``b`` first, then ``a``), broadcasting over stacks."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def log(q):
    """Quaternion logarithm of a unit quaternion: half the rotation angle times the unit axis.

    ``q`` and ``-q`` give the same result (the shorter way round), as they are the same rotation.
    """
    q = as_unit(q)
    q = np.where(q[..., :1] < 0.0, -q, q)
    vec = q[..., 1:]
    sin_half = np.linalg.norm(vec, axis=-1, keepdims=True)
    half_angle = np.arctan2(sin_half, q[..., :1])
    scale = np.where(sin_half > 1e-12, half_angle / np.where(sin_half > 1e-12, sin_half, 1.0), 1.0)
    return vec * scale


def angle(q):
    """Rotation angle in radians, in [0, pi]."""
    return 2.0 * np.linalg.norm(log(q), axis=-1)


def from_axis_angle(axis, radians):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    half = 0.5 * radians
    return np.concatenate([[np.cos(half)], np.sin(half) * axis])


EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def from_euler(radians_xyz, order="XYZ"):
    """Quaternion of a Blender Euler rotation: angles given as (x, y, z), applied in ``order``.

    Blender's ``'XYZ'`` rotates about X first, then Y, then Z (matrix ``Rz @ Ry @ Rx``).
    """
    order = order.upper()
    if order not in EULER_ORDERS:
        raise QuaternionError(f"Euler order {order!r} is not one of {', '.join(EULER_ORDERS)}")
    values = np.asarray(radians_xyz, dtype=float)
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise QuaternionError(f"Euler angles need three finite numbers, got {np.asarray(radians_xyz).tolist()}")
    result = IDENTITY
    for axis_name in order:
        turn = from_axis_angle(_AXES[axis_name], values["XYZ".index(axis_name)])
        result = multiply(turn, result)
    return result


def to_matrix(q):
    """3x3 rotation matrix (or a stack of them) of unit quaternion(s)."""
    w, x, y, z = np.moveaxis(as_unit(q), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def from_matrix(m):
    """Unit quaternion (w >= 0) of a 3x3 rotation matrix (Shepperd's method, numerically stable)."""
    m = np.asarray(m, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    diagonal = (trace, m[0, 0], m[1, 1], m[2, 2])
    largest = int(np.argmax(diagonal))
    if largest == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif largest == 1:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif largest == 2:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = as_unit(q)
    return -q if q[0] < 0 else q


def pose_distance(qa, qb):
    """Lee et al. 2002 pose difference ``||log(qa^-1 qb)||^2`` = (angle between them / 2)^2.

    ``qa`` is one quaternion, ``qb`` one or a stack; inputs need not be unit length.
    """
    qa, qb = np.broadcast_arrays(as_unit(qa), as_unit(qb))
    flat = unit_pose_distance(qa.reshape(-1, 4), qb.reshape(-1, 4))
    return flat.reshape(qa.shape[:-1]) if qa.ndim > 1 else flat[0]


def _relative_rows(a, b):
    """The relative rotation ``a^-1 b`` of unit stacks (N, 4), written out: its w is ``a . b`` and
    its vector part ``w_a v_b - w_b v_a - v_a x v_b``."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return (aw * bw + ax * bx + ay * by + az * bz, aw * bx - bw * ax - (ay * bz - az * by),
            aw * by - bw * ay - (az * bx - ax * bz), aw * bz - bw * az - (ax * by - ay * bx))


def unit_pose_distance(a, b):
    """``pose_distance`` row by row for stacks (N, 4) already of unit length (the per-frame path).

    The relative rotation ``a^-1 b`` is written out: its w is ``a . b`` and its vector part
    ``w_a v_b - w_b v_a - v_a x v_b``; the half angle is atan2(|v|, |w|), exact also near 0.
    """
    w, vx, vy, vz = _relative_rows(a, b)
    half_angle = np.arctan2(np.sqrt(vx * vx + vy * vy + vz * vz), np.abs(w))
    return half_angle * half_angle


def swing_twist_distance(qa, qb, twist_weight):
    """A pose difference that weighs the turn about the bone apart from where it points: the
    relative rotation ``r = qa^-1 qb`` split as ``r = swing * twist`` with the twist about the
    bone's own axis (+Y in a Blender bone's space), and
    ``D = (swing / 2)^2 + twist_weight * (twist / 2)^2``. The swing is the angle between where the
    bone points at ``qa`` and at ``qb``. At ``twist_weight`` 1 it is close to ``pose_distance``
    (equal for a pure swing or a pure twist); at 0 the twist does not count.

    The readable form: the twist's half angle from ``r``'s ``w`` and ``y`` (the twist quaternion
    is their normalisation), the swing's from the rest (``swing = r * twist^-1``)."""
    r = multiply(conjugate(as_unit(qa)), as_unit(qb))
    twist_half = math.atan2(abs(r[2]), abs(r[0]))  # of the two covers, the shorter turn
    swing_w = math.hypot(r[0], r[2])  # the swing's w: |(r w, r y)|
    swing_half = math.acos(min(1.0, swing_w))
    return swing_half * swing_half + float(twist_weight) * twist_half * twist_half


def unit_swing_twist_distance(a, b, twist_weight):
    """``swing_twist_distance`` row by row for unit stacks (N, 4), ``twist_weight`` one or per
    row: the relative rotation written out as in ``unit_pose_distance``; both half angles by
    atan2, exact near 0 (the swing's vector part is ``(v_x, v_z)`` of ``r``)."""
    w, vx, vy, vz = _relative_rows(a, b)
    twist_half = np.arctan2(np.abs(vy), np.abs(w))
    swing_half = np.arctan2(np.sqrt(vx * vx + vz * vz), np.sqrt(w * w + vy * vy))
    return swing_half * swing_half + twist_weight * twist_half * twist_half


def mirror_local_rotation(q, rest_source, rest_mirror):
    """Mirror a bone-local rotation across the armature's X = 0 plane onto the mirror bone.

    ``rest_source`` and ``rest_mirror`` are the two bones' 3x3 rest orientations in armature space
    (``bone.matrix_local``'s rotation part). The armature-space rotation is reflected and brought
    into the mirror bone's frame, so any bone roll is honoured; with Blender's symmetric rolls
    this is the familiar ``(w, x, -y, -z)``.
    """
    reflect = np.diag([-1.0, 1.0, 1.0])
    rest_source = np.asarray(rest_source, dtype=float)
    rest_mirror = np.asarray(rest_mirror, dtype=float)
    in_armature = rest_source @ to_matrix(q) @ rest_source.T
    mirrored = reflect @ in_armature @ reflect
    return from_matrix(rest_mirror.T @ mirrored @ rest_mirror)
