"""Coverage of a motion by a joint's examples, and suggested poses (kimono_addon.core.coverage)."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import coverage
from kimono_addon.core import example_poses as ep
from kimono_addon.core import quaternion as qn


def test_bone_directions_match_the_rotation_matrix():
    rng = np.random.default_rng(4)
    q = qn.as_unit(rng.normal(size=(20, 4)))
    expected = np.array([qn.to_matrix(r) @ coverage.BONE_AXIS for r in q])
    np.testing.assert_allclose(coverage.bone_directions(q), expected, atol=1e-12)


@given(st.floats(0, 170), st.floats(0, 359), st.floats(-170, 170))
def test_the_swing_angle_ignores_twist(swing, azimuth, twist):
    twisted = ep.from_swing_twist(swing, azimuth, twist)
    plain = ep.from_swing_twist(swing, azimuth, 0.0)
    assert coverage.angles_to_examples(twisted, plain)[0, 0] == pytest.approx(0.0, abs=1e-5)
    assert coverage.angles_to_examples(twisted, qn.IDENTITY)[0, 0] == pytest.approx(swing, abs=1e-5)
    assert coverage.angles_to_examples(twisted, plain, full=True)[0, 0] == pytest.approx(abs(twist), abs=1e-4)


def test_nearest_and_no_examples():
    examples = ep.about_axis("Z", [0, 40, 80])
    motion = ep.about_axis("Z", [10, 35, 90])
    angle, index = coverage.nearest(motion, examples)
    np.testing.assert_allclose(angle, [10, 5, 10], atol=1e-9)
    assert index.tolist() == [0, 1, 2]
    angle, index = coverage.nearest(motion, np.zeros((0, 4)))
    assert np.all(np.isinf(angle)) and index.tolist() == [-1, -1, -1]


def test_suggestions_are_the_farthest_frames_and_distinct():
    examples = ep.about_axis("Z", [0, 20])
    motion = ep.about_axis("Z", list(range(0, 121, 2)))  # the arm goes on to 120 degrees
    picked = coverage.suggest(motion, examples, count=3, separation=15.0)
    degrees = [2 * i for i in picked]
    assert degrees[0] == 120  # farthest from every example
    assert len(picked) == 3 and all(abs(a - b) >= 15 for i, a in enumerate(degrees) for b in degrees[i + 1:])
    assert all(d >= 20 + 15 for d in degrees)
    # A motion the examples cover within the separation gets no suggestion.
    assert coverage.suggest(ep.about_axis("Z", [5, 10, 15]), examples, separation=15.0) == []


def test_a_joint_without_examples_is_suggested_the_frames_farthest_from_rest():
    motion = ep.about_axis("Z", [30, 10, 80, 50, 75])
    picked = coverage.suggest(motion, np.zeros((0, 4)), count=3, separation=15.0)
    # 80 degrees first; then 30 and 50 are both 30 from rest or 80 (the earlier first), then 50 (20
    # from 30); 75 and 10 are within the separation of 80 and of rest.
    assert picked == [2, 0, 3]
    assert coverage.suggest(ep.about_axis("Z", [5, 10]), [], separation=15.0) == []  # all near rest


def test_in_a_mode_that_blends_the_rest_pose_rest_counts_as_an_example():
    from collections import namedtuple

    Target = namedtuple("Target", "joint rotation")
    targets = [Target("Arm", tuple(ep.about_axis("Z", [60])[0])), Target("Elbow", tuple(ep.about_axis("Z", [30])[0]))]
    assert len(coverage.examples_of(targets, "Arm", "paper")) == 1
    with_rest = coverage.examples_of(targets, "Arm", "fitted")
    assert len(with_rest) == 2 and np.allclose(with_rest[1], (1, 0, 0, 0))
    near_rest = ep.about_axis("Z", [5])
    assert coverage.nearest(near_rest, coverage.examples_of(targets, "Arm", "paper"))[0][0] == pytest.approx(55.0)
    assert coverage.nearest(near_rest, with_rest)[0][0] == pytest.approx(5.0)
    assert coverage.suggest(near_rest, with_rest) == []  # covered by rest: nothing to suggest
