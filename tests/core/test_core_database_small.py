"""``Database.ratios_small`` (plain Python, the per-frame path for small databases) gives
``Database.evaluate``'s ratios to rounding (numpy may add the four squares in another order),
also where its shortcut (ruling examples out by their dot product) is closest to wrong: at the
threshold and between examples equally near."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core import ratios
from kimono_addon.core.database import Database, Joint, Target

JOINTS = [Joint("ShoulderRight", "RightArm", 0.05), Joint("ElbowRight", "RightForeArm", 0.08),
          Joint("HandLeft", "LeftHand", 0.1)]


def turn(axis, radians):
    return tuple(qn.from_axis_angle(axis, radians))


TARGETS = [
    Target("S0", "ShoulderRight", (1.0, 0.0, 0.0, 0.0)),
    Target("E30", "ElbowRight", turn([0, 0, 1], 0.5)),
    Target("S45", "ShoulderRight", (0.92, 0.0, 0.0, 0.38)),
    Target("S-20", "ShoulderRight", turn([0, 0, 1], -0.35)),
    Target("E90", "ElbowRight", turn([0, 0, 1], 1.57)),
    Target("E90_again", "ElbowRight", turn([0, 0, 1], 1.57)),  # a duplicate example
    Target("S10", "ShoulderRight", turn([0, 1, 0], 0.2)),
]

component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
rotations = st.lists(component, min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1)
# Sometimes exactly an example's rotation (distance 0), scaled as F-curves leave them.
chosen = st.one_of(rotations, st.sampled_from([t.rotation for t in TARGETS]))


def _same(database, frame):
    fast, reference = database.ratios_small(frame), database.evaluate(frame).ratios
    assert isinstance(fast, list) and len(fast) == len(reference)
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mode", ratios.MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
@settings(max_examples=300, deadline=None)
@given(shoulder=chosen, elbow=chosen, scale=st.floats(min_value=0.1, max_value=3.0))
def test_small_path_equals_evaluate(mode, fallback, shoulder, elbow, scale):
    database = Database(JOINTS, TARGETS, mode, fallback)
    _same(database, {"ShoulderRight": np.array(shoulder) * scale, "ElbowRight": np.array(elbow) * scale,
                     "HandLeft": (1, 0, 0, 0)})


@pytest.mark.parametrize("mode", ratios.MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
def test_small_path_at_the_edges(mode, fallback):
    database = Database(JOINTS, TARGETS, mode, fallback)
    for shoulder, elbow in [((1, 0, 0, 0), turn([0, 0, 1], 1.57)),  # exact, and two exact duplicates
                            (turn([1, 0, 0], 2.5), turn([1, 0, 0], -2.0)),  # nothing similar: fallback
                            ((-1, 0, 0, 0), (0, 0, 0, -1))]:
        _same(database, {"ShoulderRight": shoulder, "ElbowRight": elbow, "HandLeft": (1, 0, 0, 0)})


@pytest.mark.parametrize("mode", ratios.MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
@settings(max_examples=200, deadline=None)
@given(example=st.sampled_from([t for t in TARGETS if t.joint == "ShoulderRight"]),
       axis=st.lists(component, min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
       nudge=st.sampled_from([-1e-12, -1e-15, 0.0, 1e-15, 1e-12, 1e-6]))
def test_small_path_on_the_threshold(mode, fallback, example, axis, nudge):
    # Half angle sqrt(c) from an example: its pose difference is the threshold, to rounding.
    threshold = JOINTS[0].threshold
    turn_by = tuple(qn.from_axis_angle(axis, 2.0 * (np.sqrt(threshold) + nudge)))
    shoulder = qn.multiply(example.rotation, turn_by)
    frame = {"ShoulderRight": shoulder, "ElbowRight": (1, 0, 0, 0), "HandLeft": (1, 0, 0, 0)}
    fast = Database(JOINTS, TARGETS, mode, fallback).ratios_small(frame)
    # The two paths round D alike only to an ulp or so, and ``paper`` jumps at the threshold: the
    # fast path must match the reference with the threshold a rounding error either way.
    matches = []
    for scale in (1.0, 1.0 - 1e-12, 1.0 + 1e-12):
        joints = [Joint(j.name, j.bone, j.threshold * scale) for j in JOINTS]
        reference = Database(joints, TARGETS, mode, fallback).evaluate(frame).ratios
        matches.append(np.allclose(fast, reference, rtol=0, atol=1e-12))
    assert any(matches), fast


@pytest.mark.parametrize("mode", ratios.MODES)
def test_small_path_between_equally_near_examples(mode):
    # Halfway between two examples, far outside the threshold: ``paper``'s nearest fallback picks
    # the first, as ``evaluate`` does; ``smooth`` reaches both and shares; ``fitted`` is at its
    # rest example.
    targets = [Target("A", "ShoulderRight", turn([0, 0, 1], 1.0)), Target("B", "ShoulderRight", turn([0, 0, 1], -1.0))]
    database = Database(JOINTS, targets, mode, "nearest")
    _same(database, {"ShoulderRight": (1, 0, 0, 0), "ElbowRight": (1, 0, 0, 0), "HandLeft": (1, 0, 0, 0)})
    expected = {"paper": [1.0, 0.0], "smooth": [0.5, 0.5], "fitted": [0.0, 0.0]}[mode]  # fitted: the rest pose
    assert database.ratios_small({"ShoulderRight": (1, 0, 0, 0)}) == expected


def test_small_path_rejects_what_evaluate_rejects():
    database = Database(JOINTS, TARGETS)
    with pytest.raises(qn.QuaternionError):
        database.ratios_small({"ShoulderRight": (0, 0, 0, 0), "ElbowRight": (1, 0, 0, 0), "HandLeft": (1, 0, 0, 0)})
    empty = Database(JOINTS, [])
    assert empty.ratios_small({}) == []


@settings(max_examples=200, deadline=None)
@given(shoulder=chosen, elbow=chosen, powers=st.tuples(st.sampled_from([0.25, 0.5, 1.0, 3.0]), st.sampled_from([0.5, 4.0])))
def test_small_path_equals_evaluate_with_fitted_powers(shoulder, elbow, powers):
    joints = [Joint("ShoulderRight", "RightArm", 0.05, power=powers[0]),
              Joint("ElbowRight", "RightForeArm", 0.08, power=powers[1]), Joint("HandLeft", "LeftHand", 0.1)]
    _same(Database(joints, TARGETS, "fitted"), {"ShoulderRight": shoulder, "ElbowRight": elbow, "HandLeft": (1, 0, 0, 0)})


def test_a_power_must_be_positive():
    with pytest.raises(ValueError, match="positive power"):
        Database([Joint("ShoulderRight", "RightArm", 0.05, power=0.0)], TARGETS[:1], "fitted")
