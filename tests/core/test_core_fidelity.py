"""Error statistics, leave-one-out and automatic thresholds (kimono_addon.core.fidelity)."""
import numpy as np
import pytest

from kimono_addon.core import fidelity
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database, Joint, Target


def turn(degrees, axis=(0, 1, 0)):
    return tuple(qn.from_axis_angle(axis, np.radians(degrees)))


def spaced_database(mode="paper", threshold=0.05, angles=(13, 26, 39, 52, 65)):
    joints = [Joint("ShoulderLeft", "LeftArm", threshold, "ShoulderLeft"), Joint("ElbowLeft", "LeftForeArm", 0.05)]
    targets = [Target(f"S{a}", "ShoulderLeft", turn(a)) for a in angles] + [Target("E20", "ElbowLeft", turn(20, (0, 0, 1)))]
    return Database(joints, targets, mode)


def linear_deltas(database, vertices=50, seed=1):
    """Key offsets proportional to each example's angle: interpolation is exact for them."""
    direction = np.random.default_rng(seed).normal(size=(vertices, 3))
    angles = [2 * np.degrees(np.arccos(min(1.0, abs(t.rotation[0])))) for t in database.targets]
    return np.stack([a / 100.0 * direction for a in angles])


def test_error_stats_in_millimetres():
    errors = np.array([0.001, 0.002, 0.003, 0.010])
    stats = fidelity.error_stats(errors)
    assert stats["mean"] == pytest.approx(4.0)
    assert stats["max"] == pytest.approx(10.0)
    assert stats["p95"] == pytest.approx(np.percentile(errors, 95) * 1000)
    assert fidelity.error_stats(errors, mask=[True, False, False, False])["max"] == pytest.approx(1.0)
    assert fidelity.error_stats(errors, mask=np.zeros(4, bool))["count"] == 0
    pooled = fidelity.pooled_stats([errors, errors * 2], mask=[True, True, False, False])
    assert pooled["count"] == 4 and pooled["max"] == pytest.approx(4.0)


def test_vertex_errors_checks_shapes():
    a = np.zeros((3, 3))
    b = np.array([[3.0, 4.0, 0.0], [0, 0, 0], [0, 0, 1]])
    assert fidelity.vertex_errors(a, b).tolist() == [5.0, 0.0, 1.0]
    with pytest.raises(ValueError):
        fidelity.vertex_errors(a, np.zeros((2, 3)))


def test_blend_is_base_plus_weighted_columns():
    rng = np.random.default_rng(0)
    base, cols, r = rng.normal(size=(7, 3)), rng.normal(size=(4, 7, 3)), rng.uniform(size=4)
    expected = base + sum(r[k] * cols[k] for k in range(4))
    assert np.allclose(fidelity.blend(base, cols, r), expected)


def test_nearest_only_is_one_hot_per_joint():
    database = fidelity.nearest_only(spaced_database())
    ratios = database.evaluate({"ShoulderLeft": turn(30), "ElbowLeft": turn(0)}).ratios
    assert ratios.tolist() == [0, 1, 0, 0, 0, 1]


def test_ratios_without_holds_the_target_at_zero():
    database = spaced_database()
    rotations = {"ShoulderLeft": turn(26), "ElbowLeft": turn(0)}
    r = fidelity.ratios_without(database, 1, rotations)
    assert r[1] == 0.0
    assert r[0] == pytest.approx(0.5) and r[2] == pytest.approx(0.5)  # its two equidistant neighbours
    assert r[:5].sum() == pytest.approx(1.0)


@pytest.mark.parametrize("mode", ["paper", "smooth"])
def test_leave_one_out_is_exact_inside_for_linear_shapes_and_not_at_the_ends(mode):
    database = spaced_database(mode)
    deltas = linear_deltas(database)
    errors = fidelity.joint_loo_errors(database, "ShoulderLeft", deltas, np.ones(50))
    assert set(errors) == {"S13", "S26", "S39", "S52", "S65"}
    for inside in ("S26", "S39", "S52"):
        assert errors[inside] == pytest.approx(0.0, abs=1e-9)
    assert errors["S13"] > 0.01 and errors["S65"] > 0.01  # extrapolated: the nearest stands in
    assert fidelity.joint_loo_errors(database, "ElbowLeft", deltas, np.ones(50)) == {}  # one example


def test_region_weights_scale_the_error():
    database = spaced_database()
    deltas = linear_deltas(database)
    full = fidelity.joint_loo_errors(database, "ShoulderLeft", deltas, np.ones(50))
    half = fidelity.joint_loo_errors(database, "ShoulderLeft", deltas, np.full(50, 0.5))
    assert half["S13"] == pytest.approx(full["S13"] / 2)


def test_auto_thresholds_reach_the_loo_minimum_with_the_smallest_threshold():
    database = spaced_database(threshold=0.005)  # below the spacing: every example stands alone
    deltas = linear_deltas(database)
    weights = {"ShoulderLeft": np.ones(50), "ElbowLeft": np.ones(50)}
    picked = fidelity.auto_thresholds(database, deltas, weights)
    spacing = qn.pose_distance(turn(13), turn(26))
    shoulder = picked["ShoulderLeft"]
    assert shoulder["current"] == pytest.approx(0.005)
    assert shoulder["error_mm"] < shoulder["current_error_mm"]
    assert spacing <= shoulder["threshold"] < 1.2 * spacing  # just enough to reach both neighbours
    assert picked["ElbowLeft"] == {"threshold": 0.05, "error_mm": None, "current": 0.05, "current_error_mm": None}
    tuned = fidelity.with_thresholds(database, {"ShoulderLeft": shoulder["threshold"]})
    assert tuned.joints[0].threshold == shoulder["threshold"] and tuned.joints[1].threshold == 0.05


def test_candidate_thresholds_span_the_examples_and_keep_the_current_one():
    database = spaced_database(threshold=0.0333)
    c = fidelity.candidate_thresholds(database, "ShoulderLeft")
    assert np.any(np.isclose(c, 0.0333))
    assert c.min() <= 0.5 * qn.pose_distance(turn(13), turn(26)) * 1.0001
    assert c.max() >= 2 * qn.pose_distance(turn(13), turn(65)) * 0.9999
    assert fidelity.candidate_thresholds(database, "ElbowLeft").tolist() == [0.05]


def test_rest_examples_give_the_base_shape_at_rest_and_blend_towards_it():
    database = spaced_database("smooth")
    augmented = fidelity.with_rest_examples(database)
    k = len(database.targets)
    assert len(augmented.targets) == k + 2
    at_rest = augmented.evaluate({"ShoulderLeft": turn(0), "ElbowLeft": turn(0)}).ratios
    assert np.all(at_rest[:k] == 0)  # the base shape, where plain nearest would give S13 and E20
    assert database.evaluate({"ShoulderLeft": turn(0), "ElbowLeft": turn(0)}).ratios[0] == 1.0
    half = augmented.evaluate({"ShoulderLeft": turn(6.5), "ElbowLeft": turn(0)}).ratios
    assert half[0] == pytest.approx(0.5, abs=0.01)  # halfway to S13: the rest example has the other half


def test_fitted_with_a_low_power_mixes_more_evenly_and_is_exact_at_rest():
    database = spaced_database("smooth")
    at = {"ShoulderLeft": turn(17), "ElbowLeft": turn(0)}
    steep = fidelity.with_power(database, 4.0).evaluate(at).ratios
    flat = fidelity.with_power(database, 0.5).evaluate(at).ratios
    assert steep[0] > flat[0] and flat[1] > steep[1]
    assert not np.any(fidelity.with_power(database, 2.0).evaluate({"ShoulderLeft": turn(0), "ElbowLeft": turn(0)}).ratios)
    # leave-one-out keeps the powers
    held_out = fidelity.ratios_without(fidelity.with_power(database, 0.5), 1, at)
    assert held_out[1] == 0.0 and held_out[0] > 0.0



def test_fit_powers_finds_each_joints_own_power():
    # Two joints, two targets each; the truth is each joint's blend at its own power.
    joint_of = ["A", "A", "B", "B"]
    rng = np.random.default_rng(3)
    columns = rng.normal(size=(4, 50, 3))
    by_power = {p: np.array([0.3 + 0.1 * p, 0.1, 0.5 - 0.05 * p, 0.2 * p]) for p in (0.5, 1.0, 2.0)}
    truth_powers = {"A": 0.5, "B": 2.0}
    base = rng.normal(size=(50, 3))
    truth = fidelity.blend(base, columns, fidelity.combine_powers(by_power, joint_of, truth_powers))
    cases = [(base, columns, truth, by_power)]
    assert fidelity.fit_powers(cases, joint_of, (0.5, 1.0, 2.0)) == truth_powers
    # one power for all would have been worse
    assert fidelity.combine_powers(by_power, joint_of, {"A": 1.0, "B": 1.0}).tolist() == by_power[1.0].tolist()


def test_auto_powers_pick_the_fitted_power_with_the_least_leave_one_out_error():
    # Uneven spacing: a held-out example's neighbours are at different distances, so the power
    # decides their shares; offsets curved in the angle, so neither end of the range is exact.
    database = spaced_database("smooth", angles=(10, 18, 40, 52, 70))
    deltas = linear_deltas(database) ** 2
    weights = {"ShoulderLeft": np.ones(50), "ElbowLeft": np.ones(50)}
    picked = fidelity.auto_powers(database, deltas, weights)
    shoulder = picked["ShoulderLeft"]
    by_power = {}
    for p in fidelity.POWERS:
        errors = fidelity.joint_loo_errors(fidelity.with_power(database, p), "ShoulderLeft", deltas, weights["ShoulderLeft"])
        by_power[p] = np.mean(list(errors.values())) * 1000.0
    assert shoulder["error_mm"] == pytest.approx(min(by_power.values()))
    assert by_power[shoulder["power"]] == pytest.approx(shoulder["error_mm"])
    assert len(set(np.round(list(by_power.values()), 9))) > 1  # the power matters here
    assert shoulder["current"] == 2.0 and shoulder["current_error_mm"] == pytest.approx(by_power[2.0])
    assert picked["ElbowLeft"] == {"power": 2.0, "error_mm": None, "current": 2.0, "current_error_mm": None}


def test_auto_powers_keep_the_current_power_where_leave_one_out_cannot_tell_them_apart():
    # Evenly spaced examples: each held-out one sits midway between two others (the rest pose
    # counting as one), where every power gives both a half.
    database = spaced_database("smooth")
    deltas = linear_deltas(database) ** 2
    picked = fidelity.auto_powers(database, deltas, {"ShoulderLeft": np.ones(50)})["ShoulderLeft"]
    assert picked["power"] == 2.0 and picked["error_mm"] == picked["current_error_mm"]
