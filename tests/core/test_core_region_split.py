"""Regions split anew between overlapping joints (regions.best_split) and fitted by leave-one-out
(fidelity.auto_regions)."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_addon.core import fidelity, regions
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database, Joint, Target


def normal_equations(predictions, truths):
    """G (V, J, J) and b (V, J) of cases ``predictions`` (C, J, V, 3) against ``truths`` (C, V, 3)."""
    return (np.einsum("cjvx,ckvx->vjk", predictions, predictions),
            np.einsum("cjvx,cvx->vj", predictions, truths))


def cost(x, gram, cross):
    return np.einsum("vi,vij,vj->v", x, gram, x) - 2 * np.einsum("vi,vi->v", cross, x)


def test_a_split_that_explains_the_cases_exactly_is_found(rng):
    predictions = rng.normal(size=(6, 2, 40, 3))
    share = rng.uniform(0.0, 1.0, size=40)
    total = rng.uniform(0.3, 1.0, size=40)
    exact = np.stack([share * total, (1 - share) * total], axis=1)
    truths = np.einsum("vj,cjvx->cvx", exact, predictions)
    current = np.stack([total / 2, total / 2], axis=1)
    found = regions.best_split(current, *normal_equations(predictions, truths), ridge=0.0)
    np.testing.assert_allclose(found, exact, atol=1e-9)


def test_a_split_wanting_more_than_the_total_stops_at_one_joint(rng):
    # The truth is twice the first joint's prediction: with the total kept, all of it goes there.
    predictions = rng.normal(size=(5, 2, 10, 3))
    truths = 2.0 * predictions[:, 0]
    current = np.full((10, 2), 0.4)
    found = regions.best_split(current, *normal_equations(predictions, truths))
    np.testing.assert_allclose(found, np.stack([np.full(10, 0.8), np.zeros(10)], axis=1), atol=1e-12)


def test_vertices_in_one_region_or_none_keep_their_weights(rng):
    current = np.array([[0.7, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.2, 0.0], [0.3, 0.3, 0.0]])
    predictions = rng.normal(size=(4, 3, 4, 3))
    found = regions.best_split(current, *normal_equations(predictions, 3 * predictions[:, 1]))
    np.testing.assert_array_equal(found[:3], current[:3])
    # The overlapping vertex moves all its weight to the joint that explains the truth best,
    # and never into the third joint, whose region it is not in.
    np.testing.assert_allclose(found[3], [0.0, 0.6, 0.0], atol=1e-12)


def test_where_the_cases_cannot_tell_the_joints_apart_the_split_stays():
    current = np.array([[0.8, 0.2], [0.1, 0.5]])
    predictions = np.zeros((3, 2, 2, 3))
    found = regions.best_split(current, *normal_equations(predictions, np.zeros((3, 2, 3))))
    np.testing.assert_allclose(found, current, atol=1e-12)


def random_regions(seed, joints, vertices=12):
    """A generator, regions of ``joints`` summing to at most 1 (some 0), and 5 cases' predictions."""
    rng = np.random.default_rng(seed)
    current = rng.uniform(0, 1, size=(vertices, joints)) * (rng.uniform(size=(vertices, joints)) < 0.7)
    current /= np.maximum(1.0, current.sum(axis=1, keepdims=True))
    return rng, current, rng.normal(size=(5, joints, vertices, 3))


@given(st.integers(0, 10_000), st.integers(2, 4))
def test_the_split_keeps_totals_and_beats_every_other_split(seed, joints):
    rng, current, predictions = random_regions(seed, joints)
    vertices = len(current)
    truths = rng.normal(size=(5, vertices, 3))
    gram, cross = normal_equations(predictions, truths)
    found = regions.best_split(current, gram, cross, ridge=0.0)
    np.testing.assert_allclose(found.sum(axis=1), current.sum(axis=1), atol=1e-9)
    assert np.all(found >= 0) and np.all(found[current == 0] == 0)
    # No split on the vertex's own joints does better: random ones and every corner.
    support = current > 0
    for _ in range(40):
        other = rng.dirichlet(np.ones(joints), size=vertices) * support
        other *= (current.sum(axis=1) / np.maximum(other.sum(axis=1), 1e-12))[:, None]
        assert np.all(cost(found, gram, cross) <= cost(other, gram, cross) + 1e-9)
    assert np.all(cost(found, gram, cross) <= cost(current, gram, cross) + 1e-9)


@given(st.integers(0, 10_000), st.integers(2, 4))
def test_weights_free_in_the_box_beat_every_other_point_of_it(seed, joints):
    rng, current, predictions = random_regions(seed, joints)
    vertices = len(current)
    truths = 1.5 * predictions.sum(axis=1) + rng.normal(size=(5, vertices, 3))  # wants more than 1 in all
    gram, cross = normal_equations(predictions, truths)
    found = regions.best_split(current, gram, cross, ridge=0.0, keep_totals=False)
    overlapping = (current > 0).sum(axis=1) > 1
    np.testing.assert_array_equal(found[~overlapping], current[~overlapping])
    assert np.all(found >= 0) and np.all(found <= 1 + 1e-12) and np.all(found[current == 0] == 0)
    support = current > 0
    for _ in range(40):
        other = np.where(overlapping[:, None], rng.uniform(size=(vertices, joints)) * support, current)
        corner = np.where(overlapping[:, None], rng.integers(0, 2, size=(vertices, joints)) * support, current)
        for point in (other, corner):
            assert np.all(cost(found, gram, cross) <= cost(point, gram, cross) + 1e-9)
    # Wanting more than 1 of every joint, weights reach past the old totals.
    assert np.any(found[overlapping].sum(axis=1) > current[overlapping].sum(axis=1) + 1e-6)


def test_the_boxed_split_reaches_the_exact_weights_when_they_are_inside(rng):
    predictions = rng.normal(size=(6, 2, 40, 3))
    exact = rng.uniform(0.05, 0.95, size=(40, 2))
    truths = np.einsum("vj,cjvx->cvx", exact, predictions)
    found = regions.best_split(np.full((40, 2), 0.5), *normal_equations(predictions, truths), ridge=0.0, keep_totals=False)
    np.testing.assert_allclose(found, exact, atol=1e-9)


def turn(degrees, axis):
    return tuple(qn.from_axis_angle(axis, np.radians(degrees)))


def nested_sleeve(vertices=30):
    """A shoulder whose examples move the whole sleeve, an elbow whose move only its outer half and
    less (the bag swings with the upper arm), and regions split by their sum where they nest, as
    ``generate_regions`` makes them."""
    joints = [Joint("ShoulderLeft", "LeftArm", 0.05, "ShoulderLeft"), Joint("ElbowLeft", "LeftForeArm", 0.05, "ElbowLeft")]
    shoulder, elbow = (13, 26, 39, 52, 65), (20, 40, 60, 80)
    targets = ([Target(f"S{a}", "ShoulderLeft", turn(a, (0, 1, 0))) for a in shoulder]
               + [Target(f"E{a}", "ElbowLeft", turn(a, (0, 0, 1))) for a in elbow])
    outer = np.arange(vertices) >= vertices // 2
    rng = np.random.default_rng(3)
    sleeve, cuff = rng.normal(size=(vertices, 3)), 0.2 * rng.normal(size=(vertices, 3)) * outer[:, None]
    deltas = np.stack([a / 100 * sleeve for a in shoulder] + [a / 100 * cuff for a in elbow])
    weights = {"ShoulderLeft": np.where(outer, 0.5, 1.0), "ElbowLeft": np.where(outer, 0.5, 0.0)}
    return Database(joints, targets, "paper"), deltas, weights, outer


def test_auto_regions_give_the_shoulder_more_of_the_sleeve_it_moves():
    database, deltas, weights, outer = nested_sleeve()
    fitted = fidelity.auto_regions(database, deltas, weights)
    new = fitted["weights"]
    assert fitted["error_mm"] < fitted["current_error_mm"]
    np.testing.assert_allclose(new["ShoulderLeft"] + new["ElbowLeft"], weights["ShoulderLeft"] + weights["ElbowLeft"])
    np.testing.assert_array_equal(new["ShoulderLeft"][~outer], 1.0)  # one region there: kept
    assert np.all(new["ShoulderLeft"][outer] > 0.75)


def test_auto_regions_score_a_joint_without_region_as_applied_everywhere():
    database, deltas, weights, outer = nested_sleeve()
    without_elbow = {"ShoulderLeft": weights["ShoulderLeft"]}
    fitted = fidelity.auto_regions(database, deltas, without_elbow)
    assert set(fitted["weights"]) == {"ShoulderLeft"}
    # One region left: nothing to split, and the error is the same before and after.
    np.testing.assert_array_equal(fitted["weights"]["ShoulderLeft"], weights["ShoulderLeft"])
    assert fitted["error_mm"] == pytest.approx(fitted["current_error_mm"])


def test_auto_regions_free_of_the_rule_give_the_outer_sleeve_to_both_joints():
    database, deltas, weights, outer = nested_sleeve()
    kept = fidelity.auto_regions(database, deltas, weights)
    free = fidelity.auto_regions(database, deltas, weights, keep_totals=False)
    assert free["error_mm"] < kept["error_mm"]
    total = free["weights"]["ShoulderLeft"] + free["weights"]["ElbowLeft"]
    assert np.mean(total[outer]) > 1.3 and np.all(total <= 2.0)  # most of both corrections, where both move it
    np.testing.assert_array_equal(free["weights"]["ShoulderLeft"][~outer], 1.0)
