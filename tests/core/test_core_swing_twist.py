"""The distance that weighs swing and twist apart (``distance = "swing_twist"``): its readable
form, the fast row form and the database's plain-Python path agree, a pure swing or twist gives
what the formula says, and the paper's D stays the default."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core import ratios
from kimono_addon.core.database import Database, Joint, Target
from kimono_addon.core.example_poses import from_swing_twist, swing_twist

component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
rotations = st.lists(component, min_size=4, max_size=4).map(np.array).filter(lambda q: np.linalg.norm(q) > 0.1)
weights = st.floats(min_value=0.0, max_value=4.0)


@given(a=rotations, b=rotations, weight=weights)
def test_fast_rows_equal_the_readable_form(a, b, weight):
    readable = qn.swing_twist_distance(a, b, weight)
    fast = qn.unit_swing_twist_distance(qn.as_unit(a)[None], qn.as_unit(b)[None], weight)[0]
    assert fast == pytest.approx(readable, abs=1e-9)
    # Either cover of either rotation is the same pose.
    assert qn.swing_twist_distance(-a, b, weight) == pytest.approx(readable, abs=1e-9)


@given(swing=st.floats(0.0, 179.0), azimuth=st.floats(-180.0, 180.0), twist=st.floats(-179.0, 179.0), weight=weights)
def test_swing_and_twist_counted_apart(swing, azimuth, twist, weight):
    q = from_swing_twist(swing, azimuth, twist)
    expected = math.radians(swing / 2) ** 2 + weight * math.radians(twist / 2) ** 2
    assert qn.swing_twist_distance(qn.IDENTITY, q, weight) == pytest.approx(expected, abs=1e-9)
    # The swing is the angle between where the bone points: as ``swing_twist`` measures it.
    assert swing_twist(q)[0] == pytest.approx(swing, abs=1e-6)


@given(swing=st.floats(0.0, 170.0), azimuth=st.floats(-180.0, 180.0), weight=weights)
def test_a_pure_swing_or_twist_is_the_papers_distance_at_weight_one(swing, azimuth, weight):
    q = from_swing_twist(swing, azimuth)
    assert qn.swing_twist_distance(qn.IDENTITY, q, weight) == pytest.approx(qn.pose_distance(qn.IDENTITY, q), abs=1e-9)
    twist = from_swing_twist(0.0, 0.0, swing)
    assert qn.swing_twist_distance(qn.IDENTITY, twist, 1.0) == pytest.approx(qn.pose_distance(qn.IDENTITY, twist), abs=1e-9)


def test_relative_to_the_example_not_to_rest():
    # The same twist on top of two different examples is the same small distance from each.
    e = from_swing_twist(60.0, 30.0)
    twisted = qn.multiply(e, from_swing_twist(0.0, 0.0, 40.0))
    assert qn.swing_twist_distance(e, twisted, 0.0) == pytest.approx(0.0, abs=1e-12)
    assert qn.swing_twist_distance(e, twisted, 1.0) == pytest.approx(math.radians(20.0) ** 2, abs=1e-9)


def turn(axis, radians):
    return tuple(qn.from_axis_angle(axis, radians))


TARGETS = [
    Target("S0", "ShoulderRight", (1.0, 0.0, 0.0, 0.0)),
    Target("S45", "ShoulderRight", turn([0, 0, 1], 0.8)),
    Target("S45_twisted", "ShoulderRight", qn.multiply(turn([0, 0, 1], 0.8), turn([0, 1, 0], 0.7))),
    Target("S-20", "ShoulderRight", turn([1, 0, 0], -0.35)),
    Target("E30", "ElbowRight", turn([0, 0, 1], 0.5)),
    Target("E90", "ElbowRight", turn([0, 0, 1], 1.57)),
]


def joints(weight):
    return [Joint("ShoulderRight", "RightArm", 0.05, distance="swing_twist", twist_weight=weight),
            Joint("ElbowRight", "RightForeArm", 0.08)]  # the paper's D, beside it


@pytest.mark.parametrize("mode", ratios.MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
@settings(max_examples=200, deadline=None)
@given(shoulder=st.one_of(rotations, st.sampled_from([t.rotation for t in TARGETS])), elbow=rotations,
       # Above 0: at 0, S45 and S45_twisted are the same example, and the paper's formula splits
       # a tie at distance 0 by the last bit of rounding.
       weight=st.floats(min_value=0.05, max_value=4.0), scale=st.floats(min_value=0.1, max_value=3.0))
def test_database_uses_each_joints_distance(mode, fallback, shoulder, elbow, weight, scale):
    database = Database(joints(weight), TARGETS, mode, fallback)
    frame = {"ShoulderRight": np.array(shoulder) * scale, "ElbowRight": elbow}
    evaluation = database.evaluate(frame)
    for joint, current, distance in (("ShoulderRight", shoulder, lambda q, e: qn.swing_twist_distance(q, e, weight)),
                                     ("ElbowRight", elbow, qn.pose_distance)):
        members = [i for i, t in enumerate(TARGETS) if t.joint == joint]
        d = np.array([distance(current, TARGETS[i].rotation) for i in members])
        np.testing.assert_allclose(evaluation.distances[members], d, atol=1e-9)
        threshold = 0.05 if joint == "ShoulderRight" else 0.08
        if mode == "fitted":
            expected = ratios.fitted_ratios(d, distance(current, qn.IDENTITY), threshold)
        else:
            expected = ratios.blend_ratios(d, threshold, mode, fallback)
        np.testing.assert_allclose(evaluation.ratios[members], expected, atol=1e-6)
    # The plain-Python per-frame path gives the same numbers.
    np.testing.assert_allclose(database.ratios_small(frame), evaluation.ratios, rtol=0, atol=1e-12)


def test_twist_weight_zero_ignores_the_twist():
    database = Database(joints(0.0), TARGETS, "paper", "nearest")
    twisted = qn.multiply(turn([0, 0, 1], 0.8), turn([0, 1, 0], 1.2))  # S45's direction, twisted far
    d = database.evaluate({"ShoulderRight": twisted, "ElbowRight": (1, 0, 0, 0)}).distances
    assert d[1] == pytest.approx(0.0, abs=1e-12) and d[2] == pytest.approx(0.0, abs=1e-12)
    # The whole rotation's D would put both far outside the threshold.
    assert qn.pose_distance(twisted, TARGETS[1].rotation) > 0.3


def test_default_is_the_papers_distance():
    joint = Joint("ShoulderRight", "RightArm", 0.05)
    assert joint.distance == "rotation"
    database = Database([joint], TARGETS[:4])
    q = turn([0.3, 0.5, 0.8], 1.0)
    np.testing.assert_allclose(database.evaluate({"ShoulderRight": q}).distances,
                               [qn.pose_distance(q, t.rotation) for t in TARGETS[:4]], atol=1e-12)
    assert database.describe()["joints"]["ShoulderRight"]["distance"] == "rotation"


@pytest.mark.parametrize("change", [dict(distance="swing"), dict(twist_weight=-0.1), dict(twist_weight=math.nan)])
def test_bad_distance_settings_are_refused(change):
    settings_ = dict(distance="swing_twist", twist_weight=0.5) | change
    with pytest.raises(ValueError, match="ShoulderRight"):
        Database([Joint("ShoulderRight", "RightArm", 0.05, **settings_)], TARGETS[:4])
