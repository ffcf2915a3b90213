"""The example database of one garment, and its per-frame evaluation.

A ``Database`` is compiled once from the garment's settings; ``evaluate`` turns the driving
joints' current rotations into every target's pose difference and blend ratio.
"""
import math
from dataclasses import dataclass

import numpy as np

from . import quaternion, ratios

# How a joint measures the difference between its pose and an example's: ``rotation`` is the
# paper's D over the whole rotation; ``swing_twist`` weighs the turn about the bone apart
# (``quaternion.swing_twist_distance``), since capture twists the arm a lot that the garment
# barely shows.
DISTANCES = ("rotation", "swing_twist")
DEFAULT_TWIST_WEIGHT = 0.25


@dataclass(frozen=True)
class Joint:
    name: str
    bone: str
    threshold: float
    region: str = ""
    power: float = 2.0  # the Shepard power of mode ``fitted``
    distance: str = "rotation"  # DISTANCES: the paper's D, or swing and twist weighed apart
    twist_weight: float = DEFAULT_TWIST_WEIGHT  # of distance ``swing_twist``


@dataclass(frozen=True)
class Target:
    name: str
    joint: str
    rotation: tuple  # w, x, y, z: the joint bone's local rotation at this example


@dataclass(frozen=True)
class Evaluation:
    """One frame: per target (in database order) its distance and ratio."""

    distances: np.ndarray
    ratios: np.ndarray


class Database:
    """The examples of every joint, compiled for evaluation all at once.

    Targets are kept sorted by joint, so each joint's examples form one contiguous segment and
    a frame costs a fixed handful of numpy operations whatever the number of joints. The
    per-joint functions in ``ratios`` are the readable reference this is tested against.
    """

    def __init__(self, joints, targets, mode="paper", fallback="nearest"):
        if mode not in ratios.MODES:
            raise ValueError(f"mode {mode!r} is not one of {ratios.MODES}")
        if fallback not in ratios.FALLBACKS:
            raise ValueError(f"fallback {fallback!r} is not one of {ratios.FALLBACKS}")
        self.joints = tuple(joints)
        self.targets = tuple(targets)
        self.mode = mode
        self.fallback = fallback
        joint_index = {joint.name: i for i, joint in enumerate(self.joints)}
        unknown = sorted({t.joint for t in self.targets} - set(joint_index))
        if unknown:
            raise ValueError(f"targets name joints that are not in the database: {', '.join(unknown)}")
        bad = [j.name for j in self.joints if not (j.threshold > 0 and np.isfinite(j.threshold))]
        if bad:
            raise ValueError(f"joints {', '.join(bad)} need a positive threshold")
        bad = [j.name for j in self.joints if not (j.power > 0 and np.isfinite(j.power))]
        if bad:
            raise ValueError(f"joints {', '.join(bad)} need a positive power")
        bad = [j.name for j in self.joints if j.distance not in DISTANCES]
        if bad:
            raise ValueError(f"joints {', '.join(bad)}: the distance must be one of {', '.join(DISTANCES)}")
        bad = [j.name for j in self.joints if not (j.twist_weight >= 0 and np.isfinite(j.twist_weight))]
        if bad:
            raise ValueError(f"joints {', '.join(bad)} need a twist weight of 0 or more")
        self.examples = quaternion.as_unit(np.array([t.rotation for t in self.targets], dtype=float).reshape(-1, 4))
        target_joint = np.array([joint_index[t.joint] for t in self.targets], dtype=int)
        # Sorted copy: ``_order[k]`` is the database index of the k-th sorted target.
        self._order = np.argsort(target_joint, kind="stable")
        self._segment = target_joint[self._order]
        self._sorted_examples = self.examples[self._order]
        self._thresholds = np.array([self.joints[j].threshold for j in self._segment], dtype=float)
        self._powers = np.array([self.joints[j].power for j in self._segment], dtype=float)
        # Sorted targets whose joint weighs swing and twist apart, and those joints' weights.
        swing_twist = np.array([self.joints[j].distance == "swing_twist" for j in self._segment], dtype=bool)
        self._swing_twist = swing_twist if swing_twist.any() else None
        self._twist_weights = np.array([self.joints[j].twist_weight for j in self._segment], dtype=float)[swing_twist]
        used = np.unique(self._segment)
        self._used_joints = used
        self._starts = np.searchsorted(self._segment, used)
        self._segment_of_used = np.searchsorted(used, self._segment)  # 0..len(used)-1 per sorted target
        self._used_count = len(used)
        self._used = set(used.tolist())  # joints that drive at least one target
        # For ``ratios_small``: per used joint its name, threshold, the least |dot| an example
        # within the threshold can have, and its examples as (database index, w, x, y, z).
        self._plain = [
            (self.joints[j].name, float(self.joints[j].threshold), _dot_bound(self.joints[j].threshold),
             [(int(k), *(float(v) for v in self.examples[k])) for k in self._order[self._segment == j]],
             float(self.joints[j].power),
             float(self.joints[j].twist_weight) if self.joints[j].distance == "swing_twist" else None)
            for j in used.tolist()
        ]

    def _distances(self, inputs):
        """Every sorted target's D from its joint's input (sorted order), each by its joint's distance."""
        current = inputs[self._segment]
        d = quaternion.unit_pose_distance(current, self._sorted_examples)
        if self._swing_twist is not None:
            mask = self._swing_twist
            d[mask] = quaternion.unit_swing_twist_distance(current[mask], self._sorted_examples[mask], self._twist_weights)
        return d

    def _rest_distances(self, inputs):
        """Each used joint's D from the rest pose (mode ``fitted``'s extra example)."""
        current = inputs[self._used_joints]
        rest = np.tile(quaternion.IDENTITY, (self._used_count, 1))
        d = quaternion.unit_pose_distance(current, rest)
        for i, j in enumerate(self._used_joints.tolist()):
            joint = self.joints[j]
            if joint.distance == "swing_twist":
                d[i] = quaternion.unit_swing_twist_distance(current[i:i + 1], rest[i:i + 1], joint.twist_weight)[0]
        return d

    def evaluate(self, rotations):
        """``rotations`` maps joint name to its current quaternion ``wxyz`` (any length but 0)."""
        n = len(self.targets)
        if n == 0:
            return Evaluation(np.zeros(0), np.zeros(0))
        inputs = quaternion.as_unit(np.array(
            [rotations[j.name] if i in self._used else quaternion.IDENTITY for i, j in enumerate(self.joints)], dtype=float))
        d_sorted = self._distances(inputs)
        if self.mode == "fitted":
            rest = self._rest_distances(inputs)
            r_sorted = _segment_shepard(d_sorted, self._thresholds, self._powers, self._segment_of_used,
                                        self._starts, self._used_count, rest)  # ratios.fitted_ratios
        else:
            r_sorted = _segment_ratios(d_sorted, self._thresholds, self._segment_of_used, self._starts,
                                       self._used_count, self.mode, self.fallback)
        distances = np.empty(n)
        result = np.empty(n)
        distances[self._order] = d_sorted
        result[self._order] = r_sorted
        return Evaluation(distances, result)

    def ratios_small(self, rotations):
        """``evaluate(rotations).ratios`` as a list of floats, in plain Python: the per-frame path
        for small databases, where numpy's per-call overhead is most of the cost.

        Only the examples that can matter get their exact distance (the same operations as
        ``evaluate``, so the same numbers): those that may be within the threshold (for
        ``smooth``, within its reach) and those that may be the nearest. The quaternions' dot
        product rules out the others: ``D <= c`` needs ``|q.e| >= cos(sqrt(c))``.
        """
        result = [0.0] * len(self.targets)
        for name, c, bound, examples, power, twist_weight in self._plain:
            aw, ax, ay, az = (float(v) for v in rotations[name])
            norm = math.sqrt(aw * aw + ax * ax + ay * ay + az * az)
            if not (1e-12 <= norm < math.inf):
                self.evaluate(rotations)  # raises the QuaternionError
            aw, ax, ay, az = aw / norm, ax / norm, ay / norm, az / norm
            if twist_weight is not None:
                # Swing and twist apart: the dot bound below holds for the whole rotation's D
                # only, so every example gets its distance.
                d = [_swing_twist(aw, ax, ay, az, bw, bx, by, bz, twist_weight) for _, bw, bx, by, bz in examples]
                if self.mode == "fitted":
                    r = _plain_shepard(d, c, power, _swing_twist(aw, ax, ay, az, 1.0, 0.0, 0.0, 0.0, twist_weight))
                else:
                    r = _plain_ratios(d, c, self.mode, self.fallback)
                for example, ratio in zip(examples, r):
                    result[example[0]] = ratio
                continue
            dots = [abs(aw * bw + ax * bx + ay * by + az * bz) for _, bw, bx, by, bz in examples]
            if self.mode != "paper":  # all within reach: D <= max(c, 2 D_min)
                nearest_half = math.acos(min(max(dots), 1.0))
                if self.mode == "fitted":
                    rest_half = _half_angle(aw, ax, ay, az, 1.0, 0.0, 0.0, 0.0)
                    nearest_half = min(nearest_half, rest_half)
                floor = min(bound, math.cos(min(math.sqrt(2.0) * nearest_half, math.pi / 2)) - _DOT_SLACK)
            elif self.fallback == "nearest":  # all that may be the nearest
                floor = min(bound, max(dots) - _DOT_SLACK)
            else:
                floor = bound
            chosen = [example for example, dot in zip(examples, dots) if dot >= floor]
            d = []
            for _, bw, bx, by, bz in chosen:
                half = _half_angle(aw, ax, ay, az, bw, bx, by, bz)
                d.append(half * half)
            if self.mode == "fitted":
                r = _plain_shepard(d, c, power, rest_half * rest_half)
            else:
                r = _plain_ratios(d, c, self.mode, self.fallback)
            for example, ratio in zip(chosen, r):
                result[example[0]] = ratio
        return result

    def describe(self):
        """Plain data describing the database (the first line of ``kimono_cli.py evaluate``)."""
        return {
            "mode": self.mode,
            "fallback": self.fallback,
            "joints": {j.name: {"bone": j.bone, "threshold": j.threshold, "region": j.region, "distance": j.distance,
                                **({"twist_weight": j.twist_weight} if j.distance == "swing_twist" else {})}
                       for j in self.joints},
            "targets": [
                {"name": t.name, "joint": t.joint, "rotation_wxyz": [float(v) for v in self.examples[i]]}
                for i, t in enumerate(self.targets)
            ],
        }


def _relative(aw, ax, ay, az, bw, bx, by, bz):
    """``quaternion._relative_rows`` for two unit quaternions: ``a^-1 b`` as (w, vx, vy, vz)."""
    return (aw * bw + ax * bx + ay * by + az * bz, aw * bx - bw * ax - (ay * bz - az * by),
            aw * by - bw * ay - (az * bx - ax * bz), aw * bz - bw * az - (ax * by - ay * bx))


def _swing_twist(aw, ax, ay, az, bw, bx, by, bz, twist_weight):
    """``quaternion.unit_swing_twist_distance``, operation for operation, for two unit quaternions."""
    w, vx, vy, vz = _relative(aw, ax, ay, az, bw, bx, by, bz)
    twist_half = math.atan2(abs(vy), abs(w))
    swing_half = math.atan2(math.sqrt(vx * vx + vz * vz), math.sqrt(w * w + vy * vy))
    return swing_half * swing_half + twist_weight * twist_half * twist_half


def _half_angle(aw, ax, ay, az, bw, bx, by, bz):
    """``quaternion.unit_pose_distance``'s half angle, operation for operation, for two unit quaternions."""
    w, vx, vy, vz = _relative(aw, ax, ay, az, bw, bx, by, bz)
    return math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(w))


# Margin on the dot-product bound: far above its rounding error, far below any pose difference
# that matters, so an example the bound rules out is certainly farther than the threshold.
_DOT_SLACK = 1e-9


def _dot_bound(threshold):
    """``|q.e|`` at pose difference ``D = threshold`` (half angle ``sqrt(threshold)``), less the slack."""
    half = math.sqrt(threshold)
    return math.cos(half) - _DOT_SLACK if half < math.pi / 2 else -1.0


def _segment_ratios(d, c, segment, starts, count, mode, fallback):
    """``ratios.blend_ratios`` for every joint at once; ``segment`` numbers each target's joint."""
    if mode == "smooth":
        return _segment_smooth(d, c, segment, starts, count, fallback)
    similar = d <= c
    n = np.bincount(segment, similar, count)[segment]
    total = np.bincount(segment, np.where(similar, d, 0.0), count)[segment]
    with np.errstate(divide="ignore", invalid="ignore"):
        spread = np.where(total > 0, (total - d) / ((n - 1) * total), 1.0 / n)
    r = np.where(similar, np.where(n == 1, 1.0, spread), 0.0)
    empty = n == 0
    if fallback == "nearest" and np.any(empty):
        closest = np.minimum.reduceat(d, starts)[segment]
        index = np.arange(len(d))
        first = np.minimum.reduceat(np.where(d == closest, index, len(d)), starts)
        r[first[segment[empty]]] = 1.0
    return r


def _segment_smooth(d, c, segment, starts, count, fallback):
    """``ratios.smooth_ratios`` for every joint at once."""
    r = _segment_shepard(d, c, 2.0, segment, starts, count)
    if fallback == "rest":
        r = r * np.clip(2.0 - np.minimum.reduceat(d, starts)[segment] / c, 0.0, 1.0)  # ratios.rest_fade
    return r


def _segment_shepard(d, c, power, segment, starts, count, rest=None):
    """``ratios._shepard`` for every joint at once: ``power`` one number or one per target,
    ``rest`` (one per used joint) an extra entry per joint whose share goes to no target."""
    nearest_used = np.minimum.reduceat(d, starts)
    if rest is not None:
        nearest_used = np.minimum(nearest_used, rest)
    limit_used = np.maximum(c[starts], 2.0 * nearest_used)  # ratios.reach
    nearest, limit = nearest_used[segment], limit_used[segment]
    similar = d <= limit
    rest_similar = np.zeros(count, dtype=bool) if rest is None else rest <= limit_used
    exact = similar & (d <= 0.0)
    n_exact = np.bincount(segment, exact, count) + (rest_similar & (rest <= 0.0) if rest is not None else 0)
    n_similar = np.bincount(segment, similar, count) + rest_similar
    with np.errstate(divide="ignore", invalid="ignore"):
        # ratios._shepard's scale: the nearest entry's weight is 1, none overflows.
        scale, scale_used = nearest / (limit - nearest), nearest_used / (limit_used - nearest_used)
        w = np.where(similar & (n_exact[segment] == 0), ((limit - d) * (scale / d)) ** power, 0.0)
        total = np.bincount(segment, w, count)
        if rest is not None:
            rest_power = power[starts] if np.ndim(power) else power
            total = total + np.where(rest_similar & (n_exact == 0),
                                     ((limit_used - rest) * (scale_used / rest)) ** rest_power, 0.0)
        total = total[segment]
        shared = np.where(n_exact[segment] > 0, exact / n_exact[segment], 1.0 / n_similar[segment])
        return np.where(similar, np.where((n_exact[segment] == 0) & (total > 0), w / total, shared), 0.0)


def _plain_ratios(d, c, mode, fallback):
    """``_segment_ratios`` for one joint's distances ``d`` (a list), in plain Python."""
    if mode == "smooth":
        return _plain_smooth(d, c, fallback)
    similar = [x <= c for x in d]
    n = sum(similar)
    total = 0.0
    for x, s in zip(d, similar):
        total += x if s else 0.0
    if n == 1:
        r = [1.0 if s else 0.0 for s in similar]
    elif total > 0:
        r = [(total - x) / ((n - 1) * total) if s else 0.0 for x, s in zip(d, similar)]
    else:
        r = [1.0 / n if s else 0.0 for s in similar]
    if n == 0:
        r = [0.0] * len(d)
        if fallback == "nearest" and d:
            r[d.index(min(d))] = 1.0
    return r


def _plain_smooth(d, c, fallback):
    """``_segment_smooth`` for one joint, in plain Python, operation for operation."""
    if not d:
        return []
    r = _plain_shepard(d, c, 2.0)
    if fallback == "rest":
        fade = min(max(2.0 - min(d) / c, 0.0), 1.0)
        r = [x * fade for x in r]
    return r


def _plain_shepard(d, c, power, rest=None):
    """``_segment_shepard`` for one joint, in plain Python, operation for operation."""
    nearest = min(d, default=math.inf) if rest is None else min(min(d, default=math.inf), rest)
    limit = max(c, 2.0 * nearest)
    similar = [x <= limit for x in d]
    rest_similar = rest is not None and rest <= limit
    exact = [s and x <= 0.0 for x, s in zip(d, similar)]
    n_exact = sum(exact) + (rest_similar and rest <= 0.0)
    n_similar = sum(similar) + rest_similar
    if n_exact:
        return [1.0 / n_exact if e else 0.0 for e in exact]
    scale = nearest / (limit - nearest)  # ratios._shepard's: the nearest entry's weight is 1
    w = [((limit - x) * (scale / x)) ** power if s else 0.0 for x, s in zip(d, similar)]
    total = 0.0
    for x in w:
        total += x
    if rest_similar:
        total += ((limit - rest) * (scale / rest)) ** power
    if total > 0:
        return [x / total if s else 0.0 for x, s in zip(w, similar)]
    return [1.0 / n_similar if s else 0.0 for s in similar]
