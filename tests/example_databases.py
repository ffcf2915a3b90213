"""Small pose databases shared by the core and lab tests (no Blender)."""
import numpy as np

from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database, Joint, Target


def turn(degrees, axis=(0, 1, 0)):
    return tuple(qn.from_axis_angle(axis, np.radians(degrees)))


def spaced_database(mode="paper", threshold=0.05, angles=(13, 26, 39, 52, 65)):
    joints = [Joint("ShoulderLeft", "LeftArm", threshold, "ShoulderLeft"), Joint("ElbowLeft", "LeftForeArm", 0.05)]
    targets = [Target(f"S{a}", "ShoulderLeft", turn(a)) for a in angles] + [Target("E20", "ElbowLeft", turn(20, (0, 0, 1)))]
    return Database(joints, targets, mode)


def linear_deltas(database, vertices=50, seed=1):
    """Key offsets proportional to each example's angle: interpolation is exact for them."""
    direction = np.random.default_rng(seed).normal(size=(vertices, 3))
    angles = [2 * np.degrees(np.arccos(min(1.0, abs(t.rotation[0])))) for t in database.targets]
    return np.stack([a / 100.0 * direction for a in angles])
