"""Error statistics, leave-one-out and automatic thresholds (kimono_addon.core.fidelity)."""
from dataclasses import replace

import numpy as np
import pytest
from example_databases import linear_deltas, spaced_database, turn

from kimono_addon.core import fidelity
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database


def with_power(database, power):
    """``database`` in mode fitted with every joint at ``power`` (the lab's what-if, spelled out)."""
    return Database([replace(j, power=float(power)) for j in database.joints], database.targets, "fitted", database.fallback)


def test_error_stats_in_millimetres():
    errors = np.array([0.001, 0.002, 0.003, 0.010])
    stats = fidelity.error_stats(errors)
    assert stats["mean"] == pytest.approx(4.0)
    assert stats["max"] == pytest.approx(10.0)
    assert stats["p95"] == pytest.approx(np.percentile(errors, 95) * 1000)
    assert fidelity.error_stats(errors, mask=[True, False, False, False])["max"] == pytest.approx(1.0)
    assert fidelity.error_stats(errors, mask=np.zeros(4, bool))["count"] == 0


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
        errors = fidelity.joint_loo_errors(with_power(database, p), "ShoulderLeft", deltas, weights["ShoulderLeft"])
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
