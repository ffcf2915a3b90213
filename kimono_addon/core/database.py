"""The example database of one garment, and its per-frame evaluation.

A ``Database`` is compiled once from the garment's settings; ``evaluate`` turns the driving
joints' current rotations into every target's pose difference and blend ratio.
"""
from dataclasses import dataclass

import numpy as np

from . import quaternion, ratios


@dataclass(frozen=True)
class Joint:
    name: str
    bone: str
    threshold: float
    region: str = ""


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
        self._examples = quaternion.as_unit(np.array([t.rotation for t in self.targets], dtype=float).reshape(-1, 4))
        self._target_joint = np.array([joint_index[t.joint] for t in self.targets], dtype=int)
        # Per joint: the slice of targets it drives (indices into the target list).
        self._members = [np.flatnonzero(self._target_joint == j) for j in range(len(self.joints))]

    def evaluate(self, rotations):
        """``rotations`` maps joint name to its current quaternion ``wxyz`` (any length but 0)."""
        n = len(self.targets)
        distances = np.zeros(n)
        result = np.zeros(n)
        for joint, members in zip(self.joints, self._members):
            if members.size == 0:
                continue
            d = quaternion.pose_distance(rotations[joint.name], self._examples[members])
            distances[members] = d
            result[members] = ratios.blend_ratios(d, joint.threshold, self.mode, self.fallback)
        return Evaluation(distances, result)

    def describe(self):
        """Plain data describing the database (the first line of ``kimono_cli.py evaluate``)."""
        return {
            "mode": self.mode,
            "fallback": self.fallback,
            "joints": {j.name: {"bone": j.bone, "threshold": j.threshold, "region": j.region} for j in self.joints},
            "targets": [
                {"name": t.name, "joint": t.joint, "rotation_wxyz": [float(v) for v in self._examples[i]]}
                for i, t in enumerate(self.targets)
            ],
        }
