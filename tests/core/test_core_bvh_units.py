"""A BVH clip's units from its skeleton's height."""
import math
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import bvh_units

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _skeleton(height, up="Y"):
    """A stick figure ``height`` tall: hips at half height, a leg down, a spine and head up, arms out."""
    half = height / 2
    def offset(x, vertical):
        return f"{x:.9g} {vertical:.9g} 0" if up == "Y" else f"{x:.9g} 0 {vertical:.9g}"
    return f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT LeftUpLeg
  {{
    OFFSET {offset(0.1 * height, -0.05 * height)}
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {{
      OFFSET {offset(0, -(half - 0.05 * height))}
    }}
  }}
  JOINT Spine
  {{
    OFFSET {offset(0, 0.3 * height)}
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT LeftArm
    {{
      OFFSET {offset(0.9 * height, 0)}
      CHANNELS 3 Zrotation Yrotation Xrotation
    }}
    End Site
    {{
      OFFSET {offset(0, half - 0.3 * height)}
    }}
  }}
}}
MOTION
Frames: 1
Frame Time: 0.04
0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
"""


@pytest.mark.parametrize("up", ["Y", "Z"])
@pytest.mark.parametrize("unit", list(bvh_units.UNITS))
def test_a_person_in_any_unit_is_found_in_it(unit, up):
    for metres in (1.5, 1.7, 1.95):
        height = bvh_units.rest_height(_skeleton(metres / bvh_units.UNITS[unit], up))
        assert height == pytest.approx(metres / bvh_units.UNITS[unit])
        name, scale, message = bvh_units.unit_of(height)
        assert (name, message) == (unit, "")
        assert scale == bvh_units.UNITS[unit]


def test_the_cmu_sample_is_in_cmu_units():
    text = open(os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")).read()
    name, scale, message = bvh_units.unit_of(bvh_units.rest_height(text))
    assert scale == pytest.approx(0.0564, abs=1e-4) and message == ""


def test_no_person_is_said():
    assert "pass --bvh-scale" in bvh_units.unit_of(1e7)[2]
    with pytest.raises(bvh_units.BvhUnitsError):
        bvh_units.unit_of(0.0)
    with pytest.raises(bvh_units.BvhUnitsError):
        bvh_units.rest_height("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n}\nMOTION\n")
    with pytest.raises(bvh_units.BvhUnitsError):
        bvh_units.rest_height("HIERARCHY\nROOT Hips\n{\n OFFSET x y z\n")


@given(st.floats(1e-4, 1e6))
def test_the_unit_chosen_is_the_closest_to_a_person(height):
    name, scale, _ = bvh_units.unit_of(height)
    best = abs(math.log(height * scale / bvh_units.PERSON_HEIGHT))
    assert all(best <= abs(math.log(height * s / bvh_units.PERSON_HEIGHT)) + 1e-12 for s in bvh_units.UNITS.values())


@given(st.text(max_size=300))
def test_any_text_is_a_height_or_the_units_error(text):
    try:
        height = bvh_units.rest_height(text)
    except bvh_units.BvhUnitsError:
        return
    assert height >= 0
