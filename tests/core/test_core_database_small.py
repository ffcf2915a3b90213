"""``Database.evaluate_small`` (plain Python, the per-frame path for small databases) gives
``Database.evaluate``'s numbers to rounding (numpy may add the four squares in another order)."""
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
    fast, reference = database.evaluate_small(frame), database.evaluate(frame)
    np.testing.assert_allclose(fast.distances, reference.distances, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fast.ratios, reference.ratios, rtol=0, atol=1e-12)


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


def test_small_path_rejects_what_evaluate_rejects():
    database = Database(JOINTS, TARGETS)
    with pytest.raises(qn.QuaternionError):
        database.evaluate_small({"ShoulderRight": (0, 0, 0, 0), "ElbowRight": (1, 0, 0, 0), "HandLeft": (1, 0, 0, 0)})
    empty = Database(JOINTS, [])
    assert empty.evaluate_small({}).ratios.shape == (0,)
