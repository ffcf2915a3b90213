"""The body cut into parts by its weights, and which parts a garment covers (kimono_addon.core.body_parts)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import body_parts


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 400), st.integers(0, 300), st.floats(0.01, 0.5), st.integers(0, 2**31 - 1))
def test_the_grid_search_agrees_with_every_pair_compared(points, others, reach, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-1, 1, (points, 3)), rng.uniform(-1, 1, (others, 3)) * rng.uniform(0.1, 1.0)
    np.testing.assert_array_equal(body_parts.near_any(a, b, reach, chunk=97),
                                  body_parts.near_any_reference(a, b, reach))


def test_a_dense_cell_is_compared_in_pieces_with_the_same_answer(monkeypatch):
    rng = np.random.default_rng(1)
    others = rng.uniform(0.0, 0.01, (3000, 3))  # all in one cell
    points = rng.uniform(-0.02, 0.03, (500, 3))
    expected = body_parts.near_any_reference(points, others, 0.005)
    monkeypatch.setattr(body_parts, "PAIRS", 1000)  # a point's pairs alone are more than a piece
    np.testing.assert_array_equal(body_parts.near_any(points, others, 0.005), expected)
    assert expected.any() and not expected.all()


def test_a_point_on_the_reach_or_in_the_next_cell_but_one_is_found_and_one_beyond_is_not():
    others = np.array([[0.0, 0.0, 0.0]])
    points = np.array([[0.1, 0.0, 0.0], [0.0999, 0.0, 0.0], [0.1001, 0.0, 0.0], [0.0, -0.07, -0.07]])
    assert body_parts.near_any(points, others, 0.1).tolist() == [True, True, False, True]
    with pytest.raises(ValueError):
        body_parts.near_any(points, others, 0.0)


def _arm(n=30):
    """A chain Upper -> Lower -> Hand along x: each bone carries its third of the vertices, with
    the hand's skin shared with its parent."""
    weights = np.zeros((3 * n, 3))
    weights[:n, 0] = 1.0
    weights[n:2 * n, 1] = 1.0
    weights[2 * n:, 2] = 0.6
    weights[2 * n:, 1] = 0.4  # the hand's skin, weighed 0.4 to the lower arm as well
    return weights, ["Upper", "Lower", "Hand"], {"Upper": None, "Lower": "Upper", "Hand": "Lower"}


def test_a_part_is_the_skin_its_bone_owns_and_shared_skin_joins_the_parent():
    weights, names, parents = _arm()
    apart = dict(body_parts.part_points(weights, names, parents, shared=None))
    assert set(apart) == {"Upper", "Lower", "Hand"}
    assert apart["Upper"].tolist() == list(range(30))
    assert apart["Lower"].tolist() == list(range(30, 90))  # weighs the hand's skin above OWN too
    merged = dict(body_parts.part_points(weights, names, parents))
    assert set(merged) == {"Upper", "Lower"} and merged["Lower"].tolist() == list(range(30, 90))
    # A group that is no deforming bone's (a corrective group) makes no part.
    assert "Hand" not in dict(body_parts.part_points(weights, names, {"Upper": None, "Lower": "Upper"}, None))


def test_a_bone_with_too_little_skin_has_no_part_and_a_looping_hierarchy_ends():
    weights, names, parents = _arm(n=10)  # 10 vertices each: below MIN_POINTS
    assert [name for name, _ in body_parts.part_points(weights, names, parents, None)] == ["Lower"]
    # Each bone shares all its skin with its parent, round a loop: each climb ends where it began.
    looped = {"Upper": "Hand", "Lower": "Upper", "Hand": "Lower"}
    assert [name for name, _ in body_parts.part_points(np.full((30, 3), 0.5), names, looped)] == names
    assert body_parts.part_points(np.zeros((0, 0)), [], {}) == []


def test_a_part_is_covered_when_enough_of_its_skin_is_near_the_garment():
    weights, names, parents = _arm()
    skin = np.column_stack([np.arange(90) * 0.01, np.zeros(90), np.zeros(90)])
    found = body_parts.part_points(weights, names, parents, None)
    sleeve = skin[:35] + [0.0, 0.025, 0.0]  # over the upper arm and the start of the lower
    assert [name for name, _ in body_parts.covered(found, skin, sleeve)] == ["Upper"]
    assert [name for name, _ in body_parts.covered(found, skin, sleeve, share=0.1)] == ["Upper", "Lower"]
    assert body_parts.covered(found, skin, sleeve + [0.0, 0.1, 0.0]) == []  # too far off
