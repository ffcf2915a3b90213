"""The per-garment example database evaluated over several driving joints."""
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core import ratios
from kimono_addon.core.database import Database, Joint, Target

JOINTS = [
    Joint("ShoulderRight", "RightArm", 0.05, "ShoulderRight"),
    Joint("ElbowRight", "RightForeArm", 0.08),
    Joint("HandLeft", "LeftHand", 0.1),  # drives no target
]


def turn(axis, radians):
    return tuple(qn.from_axis_angle(axis, radians))


TARGETS = [
    Target("ShoulderRight_0", "ShoulderRight", (1.0, 0.0, 0.0, 0.0)),
    Target("ElbowRight_30", "ElbowRight", turn([0, 0, 1], 0.5)),
    Target("ShoulderRight_45", "ShoulderRight", (0.92, 0.0, 0.0, 0.38)),  # not unit: normalised
    Target("ShoulderRight_-20", "ShoulderRight", turn([0, 0, 1], -0.35)),
    Target("ElbowRight_90", "ElbowRight", turn([0, 0, 1], 1.57)),
]

component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
rotations = st.lists(component, min_size=4, max_size=4).map(np.array).filter(lambda q: np.linalg.norm(q) > 0.1)


@pytest.mark.parametrize("mode", ratios.MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
@given(shoulder=rotations, elbow=rotations, scale=st.floats(min_value=0.1, max_value=3.0))
def test_evaluate_matches_per_joint_ratios(mode, fallback, shoulder, elbow, scale):
    database = Database(JOINTS, TARGETS, mode, fallback)
    frame = database.evaluate({"ShoulderRight": scale * shoulder, "ElbowRight": elbow, "HandLeft": [1, 0, 0, 0]})
    for joint, current in (("ShoulderRight", shoulder), ("ElbowRight", elbow)):
        members = [i for i, t in enumerate(TARGETS) if t.joint == joint]
        examples = np.array([TARGETS[i].rotation for i in members])
        d = qn.pose_distance(current, examples)
        np.testing.assert_allclose(frame.distances[members], d, atol=1e-12)
        threshold = next(j.threshold for j in JOINTS if j.name == joint)
        if mode == "fitted":
            expected = ratios.fitted_ratios(d, qn.pose_distance(current, qn.IDENTITY), threshold)
        else:
            expected = ratios.blend_ratios(d, threshold, mode, fallback)
        np.testing.assert_allclose(frame.ratios[members], expected, atol=1e-12)
        # a joint's ratios are its own business: they sum to 1 (less with 'rest' or the rest example)
        assert frame.ratios[members].sum() == pytest.approx(1.0) or fallback == "rest" or mode == "fitted"


@given(shoulder=rotations, elbow=rotations)
def test_evaluate_treats_q_and_minus_q_alike(shoulder, elbow):
    database = Database(JOINTS, TARGETS, "smooth")
    a = database.evaluate({"ShoulderRight": shoulder, "ElbowRight": elbow, "HandLeft": [1, 0, 0, 0]})
    b = database.evaluate({"ShoulderRight": -shoulder, "ElbowRight": -elbow, "HandLeft": [-1, 0, 0, 0]})
    np.testing.assert_allclose(a.distances, b.distances, atol=1e-12)
    np.testing.assert_allclose(a.ratios, b.ratios, atol=1e-9)


def test_evaluate_at_an_example_pose():
    database = Database(JOINTS, TARGETS, "smooth")
    frame = database.evaluate({"ShoulderRight": [-0.92, 0.0, 0.0, -0.38], "ElbowRight": turn([0, 0, 1], 1.57)})
    np.testing.assert_allclose(frame.ratios, [0, 0, 1, 0, 1], atol=1e-12)
    assert frame.distances[2] == pytest.approx(0.0, abs=1e-20)
    paper = Database(JOINTS, TARGETS, "paper").evaluate({"ShoulderRight": [1, 0, 0, 0], "ElbowRight": [1, 0, 0, 0]})
    # Shoulder: D = (0, ~0.15, ~0.031) -> only 0 and -20 similar; paper gives them 1/(n-1) = 1 and 0.
    np.testing.assert_allclose(paper.ratios[[0, 2, 3]], [1.0, 0.0, 0.0], atol=1e-12)
    # Elbow: neither within 0.08 of the rest pose: the nearest (30 deg) takes it.
    np.testing.assert_allclose(paper.ratios[[1, 4]], [1.0, 0.0])


def test_evaluate_without_targets_and_with_unused_joints():
    empty = Database(JOINTS, [], "paper")
    frame = empty.evaluate({})
    assert frame.distances.shape == (0,) and frame.ratios.shape == (0,)


def test_constructor_checks():
    with pytest.raises(ValueError, match="mode"):
        Database(JOINTS, TARGETS, mode="fast")
    with pytest.raises(ValueError, match="fallback"):
        Database(JOINTS, TARGETS, fallback="zero")
    with pytest.raises(ValueError, match="KneeLeft"):
        Database(JOINTS, TARGETS + [Target("Knee_1", "KneeLeft", (1, 0, 0, 0))])
    with pytest.raises(qn.QuaternionError):
        Database(JOINTS, [Target("Zero", "ShoulderRight", (0, 0, 0, 0))])


def test_describe():
    database = Database(JOINTS, TARGETS, "smooth", "rest")
    described = database.describe()
    json.dumps(described)  # plain data
    assert described["mode"] == "smooth"
    assert described["fallback"] == "rest"
    assert list(described["joints"]) == ["ShoulderRight", "ElbowRight", "HandLeft"]
    assert described["joints"]["ShoulderRight"] == {"bone": "RightArm", "threshold": 0.05, "region": "ShoulderRight",
                                                    "distance": "rotation"}
    assert described["joints"]["ElbowRight"]["region"] == ""
    assert [t["name"] for t in described["targets"]] == [t.name for t in TARGETS]
    assert [t["joint"] for t in described["targets"]] == [t.joint for t in TARGETS]
    for entry in described["targets"]:
        assert np.linalg.norm(entry["rotation_wxyz"]) == pytest.approx(1.0)
        assert all(type(v) is float for v in entry["rotation_wxyz"])
    np.testing.assert_allclose(described["targets"][2]["rotation_wxyz"], qn.as_unit([0.92, 0.0, 0.0, 0.38]))


@given(shoulder=rotations, elbow=rotations)
def test_the_largest_threshold_and_power_stay_finite_on_both_paths(shoulder, elbow):
    joints = [Joint("ShoulderRight", "RightArm", 1e6, power=100.0), Joint("ElbowRight", "RightForeArm", 1e6, power=0.05),
              Joint("HandLeft", "LeftHand", 0.1)]
    database = Database(joints, TARGETS, "fitted")
    pose = {"ShoulderRight": shoulder, "ElbowRight": elbow, "HandLeft": [1, 0, 0, 0]}
    fast = database.evaluate(pose).ratios
    assert np.all(np.isfinite(fast))
    np.testing.assert_allclose(database.ratios_small(pose), fast, atol=1e-12)
    for joint in joints[:2]:
        members = [i for i, t in enumerate(TARGETS) if t.joint == joint.name]
        d = qn.pose_distance(pose[joint.name], np.array([TARGETS[i].rotation for i in members]))
        expected = ratios.fitted_ratios(d, qn.pose_distance(pose[joint.name], qn.IDENTITY), joint.threshold, joint.power)
        np.testing.assert_allclose(fast[members], expected, atol=1e-12)
