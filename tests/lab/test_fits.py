"""The lab's what-ifs and pooled statistics (kimono_lab.fits)."""
import numpy as np
import pytest
from example_databases import spaced_database, turn

from kimono_addon.core import fidelity
from kimono_lab import fits


def test_pooled_stats_pool_every_vertex_of_every_pose():
    errors = np.array([0.001, 0.002, 0.003, 0.010])
    pooled = fits.pooled_stats([errors, errors * 2], mask=[True, True, False, False])
    assert pooled["count"] == 4 and pooled["max"] == pytest.approx(4.0)


def test_nearest_only_is_one_hot_per_joint():
    database = fits.nearest_only(spaced_database())
    ratios = database.evaluate({"ShoulderLeft": turn(30), "ElbowLeft": turn(0)}).ratios
    assert ratios.tolist() == [0, 1, 0, 0, 0, 1]


def test_rest_examples_give_the_base_shape_at_rest_and_blend_towards_it():
    database = spaced_database("smooth")
    augmented = fits.with_rest_examples(database)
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
    steep = fits.with_power(database, 4.0).evaluate(at).ratios
    flat = fits.with_power(database, 0.5).evaluate(at).ratios
    assert steep[0] > flat[0] and flat[1] > steep[1]
    assert not np.any(fits.with_power(database, 2.0).evaluate({"ShoulderLeft": turn(0), "ElbowLeft": turn(0)}).ratios)
    # leave-one-out keeps the powers
    held_out = fidelity.ratios_without(fits.with_power(database, 0.5), 1, at)
    assert held_out[1] == 0.0 and held_out[0] > 0.0


def test_fit_powers_finds_each_joints_own_power():
    # Two joints, two targets each; the truth is each joint's blend at its own power.
    joint_of = ["A", "A", "B", "B"]
    rng = np.random.default_rng(3)
    columns = rng.normal(size=(4, 50, 3))
    by_power = {p: np.array([0.3 + 0.1 * p, 0.1, 0.5 - 0.05 * p, 0.2 * p]) for p in (0.5, 1.0, 2.0)}
    truth_powers = {"A": 0.5, "B": 2.0}
    base = rng.normal(size=(50, 3))
    truth = fidelity.blend(base, columns, fits.combine_powers(by_power, joint_of, truth_powers))
    cases = [(base, columns, truth, by_power)]
    assert fits.fit_powers(cases, joint_of, (0.5, 1.0, 2.0)) == truth_powers
    # one power for all would have been worse
    assert fits.combine_powers(by_power, joint_of, {"A": 1.0, "B": 1.0}).tolist() == by_power[1.0].tolist()


def test_with_swing_twist_sets_every_joint():
    from kimono_addon.core.database import Database, Joint, Target
    from kimono_lab import fits

    database = Database([Joint("ShoulderLeft", "LeftArm", 0.05), Joint("ElbowLeft", "LeftForeArm", 0.05)],
                        [Target("S", "ShoulderLeft", (1, 0, 0, 0))], "smooth", "rest")
    changed = fits.with_swing_twist(database, 0.1)
    assert [(j.distance, j.twist_weight) for j in changed.joints] == [("swing_twist", 0.1)] * 2
    assert (changed.mode, changed.fallback, changed.targets) == ("smooth", "rest", database.targets)
