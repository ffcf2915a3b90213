"""The poses examples are made at, and their names (kimono_addon.core.example_poses)."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import example_poses as ep
from kimono_addon.core import quaternion as qn


def bone_direction(q):
    return qn.to_matrix(q) @ ep.BONE_AXIS


@given(st.floats(0.0, 179.0), st.floats(0.0, 359.0), st.floats(-179.0, 179.0))
def test_swing_twist_round_trip(swing, azimuth, twist):
    q = ep.from_swing_twist(swing, azimuth, twist)
    got_swing, got_twist = ep.swing_twist(q)
    assert got_swing == pytest.approx(swing, abs=1e-6)
    if swing < 179.0:
        assert (got_twist - twist + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)
    a, s = math.radians(azimuth), math.radians(swing)
    np.testing.assert_allclose(bone_direction(q), [math.sin(s) * math.cos(a), math.cos(s), math.sin(s) * math.sin(a)],
                               atol=1e-9)


def test_about_axis_turns_the_bone_by_each_angle():
    poses = ep.about_axis("Z", [0, 30, 90])
    assert [round(math.degrees(qn.angle(q)), 6) for q in poses] == [0, 30, 90]
    np.testing.assert_allclose(bone_direction(poses[2]), [-1, 0, 0], atol=1e-12)  # +Y about +Z: towards -X


def test_swing_grid_covers_the_sphere_evenly():
    grid = ep.swing_grid(30, max_swing=180, twists=[0])
    directions = np.array([bone_direction(q) for q in grid])
    swings = np.degrees(np.arccos(np.clip(directions[:, 1], -1, 1)))
    assert sorted(set(np.round(swings).astype(int))) == [0, 30, 60, 90, 120, 150, 180]
    assert len(grid) == 1 + 6 + 10 + 12 + 10 + 6 + 1
    # Neighbours on a ring are about a step apart; every direction is distinct.
    nearest = [np.degrees(np.arccos(np.clip(np.delete(directions @ d, i), -1, 1))).min() for i, d in enumerate(directions)]
    assert min(nearest) > 25.0 and max(nearest) < 32.0
    assert len(ep.swing_grid(30, max_swing=60, twists=[-20, 0, 20])) == 3 * (1 + 6 + 10)


@pytest.mark.parametrize("call, message", [
    (lambda: ep.about_axis("W", [10]), "axis must be X, Y or Z"),
    (lambda: ep.about_axis("X", []), "at least one angle"),
    (lambda: ep.about_axis("X", [float("nan")]), "finite degrees"),
    (lambda: ep.swing_grid(0.5), "between 1 and 180"),
    (lambda: ep.swing_grid(1.0, twists=range(9)), "at most 2000"),
])
def test_bad_pose_requests_are_one_clear_error(call, message):
    with pytest.raises(ep.PoseSpecError, match=message):
        call()


def test_example_names_are_distinct_and_fit_in_a_blender_name():
    q = ep.from_swing_twist(45, 90, 30)
    assert ep.example_name("ShoulderLeft", q) == "ShoulderLeft_s45_d90_t30"
    assert ep.example_name("ShoulderLeft", q, {"ShoulderLeft_s45_d90_t30"}) == "ShoulderLeft_s45_d90_t30_2"
    assert ep.example_name("ElbowLeft", qn.IDENTITY) == "ElbowLeft_s0"
    assert len(ep.example_name("J" * 80, q).encode()) <= 63


def test_poses_that_repeat_another_are_kept_once():
    from kimono_addon.core import example_poses as ep

    rotations = ep.about_axis("X", [10, 10.2, 30, -350, 30.6])
    kept, repeated = ep.distinct(rotations)
    assert repeated == 2 and len(kept) == 3
    assert np.allclose(kept, [rotations[0], rotations[2], rotations[4]])
    assert ep.distinct([])[1] == 0
