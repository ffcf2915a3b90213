import numpy as np
from closed_meshes import box, joined
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_lab.winding import winding_numbers


def test_box_inside_and_outside():
    v, t = box()
    w = winding_numbers([[0, 0, 0], [0.49, 0.49, -0.49], [0.51, 0, 0], [3, 2, 1]], v, t)
    assert np.allclose(w, [1, 1, 0, 0], atol=1e-9)


def test_reversed_box_counts_minus_one():
    v, t = box()
    assert np.isclose(winding_numbers([[0.1, 0.2, 0.3]], v, t[:, ::-1])[0], -1.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-1.5, 1.5)] * 3), min_size=1, max_size=50))
def test_overlapping_parts_count_how_many_contain_the_point(raw):
    p = np.array(raw)
    first, second = box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), box((0.5, 0.2, 0.0), (1.0, 0.6, 0.8))
    v, t = joined(first, second)
    inside_first = np.all(np.abs(p) < 0.5, axis=1)
    inside_second = np.all(np.abs(p - [0.5, 0.2, 0.0]) < [0.5, 0.3, 0.4], axis=1)
    near_a_face = np.any(np.abs(np.abs(p) - 0.5) < 1e-6, axis=1) | np.any(
        np.abs(np.abs(p - [0.5, 0.2, 0.0]) - [0.5, 0.3, 0.4]) < 1e-6, axis=1)
    expected = inside_first.astype(float) + inside_second
    assert np.allclose(winding_numbers(p, v, t)[~near_a_face], expected[~near_a_face], atol=1e-6)
