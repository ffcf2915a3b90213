"""The sample's pose sets: validation frames spread over a clip, and the reach database's plan."""
import numpy as np
import pytest

from kimono_addon.core import coverage, example_poses
from kimono_addon.core import quaternion as qn
from kimono_lab.assets import poses


def test_spread_frames_are_distinct_and_farthest_first():
    rng = np.random.default_rng(3)
    rotations = {b: qn.as_unit(rng.normal(size=(200, 4))) for b in ("A", "B")}
    picked = poses.spread_frames(rotations, 12)
    assert len(set(picked)) == 12 and picked == sorted(picked)
    assert picked == poses.spread_frames(rotations, 12)  # deterministic
    # The first pick is the frame farthest from rest by its largest bone turn.
    turns = np.stack([np.degrees(2 * np.arccos(np.clip(np.abs(rotations[b][:, 0]), 0, 1))) for b in "AB"], 1).max(1)
    assert int(np.argmax(turns)) in picked


def test_spread_frames_pick_each_pose_once():
    turn = qn.from_axis_angle([0, 0, 1], 0.5)
    clip = {"A": np.array([[1.0, 0.0, 0.0, 0.0], turn, turn, -turn, [1.0, 0.0, 0.0, 0.0]])}
    assert poses.spread_frames(clip, 10) == [1]


# As the sample body holds the arm (measured: kimono_lab.assets.check; tests/assets checks the plan):
# straight down it is in the torso, a little out to the side it is clear.
@pytest.mark.parametrize("direction, reaches", [((0, 0, -1), False), ((0.17, 0, -0.98), True), ((1, 0, 0), True),
                                                ((0, -1, 0), True), ((0, 0, 1), True), ((-0.1, -0.7, -0.7), True),
                                                ((-0.5, -0.8, 0), False), ((-0.9, 0, -0.4), False),
                                                ((-0.3, 0.2, -0.9), False), ((0, 0.9, -0.4), False),
                                                ((0.3, 0.9, -0.4), True)])
def test_where_a_left_arm_reaches(direction, reaches):
    assert poses.arm_reaches(np.array(direction) / np.linalg.norm(direction)) == reaches


def test_elbow_plan_covers_its_band():
    plan = np.array(poses.reach_elbow())
    swing = np.array([example_poses.swing_twist(q)[0] for q in plan])
    assert swing.max() <= poses.ELBOW_MAX + 1e-3 and swing.min() >= poses.ELBOW_STEP - 1e-3  # 6 decimals
    # Any forearm direction in the band, flexed 20-150 degrees, is within 15 degrees of an example.
    rng = np.random.default_rng(0)
    low, high = poses.ELBOW_BAND
    probes = [example_poses.from_swing_twist(s, a) for s, a in zip(rng.uniform(20, poses.ELBOW_MAX, 500),
                                                                   rng.uniform(low, high, 500))
              if poses.elbow_reaches(s, a)]  # not folded into the chest, where the plan has none
    degrees, _ = coverage.nearest(probes, plan)
    assert degrees.max() <= 17.0 and np.mean(degrees <= 15.0) >= 0.99
