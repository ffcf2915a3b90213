"""RBF and scaled Shepard ratios and their leave-one-out fits (kimono_lab.kernels)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import fidelity, ratios
from kimono_addon.core import quaternion as qn
from kimono_addon.core.database import Database, Joint, Target
from kimono_lab import fits, kernels

UNEVEN = (10, 18, 40, 52, 70)


def turn(degrees, axis=(0, 1, 0)):
    return qn.from_axis_angle(axis, np.radians(degrees))


def uneven_database(angles=UNEVEN):
    joints = [Joint("ShoulderLeft", "LeftArm", 0.05, "ShoulderLeft"), Joint("ElbowLeft", "LeftForeArm", 0.05)]
    targets = [Target(f"S{a}", "ShoulderLeft", tuple(turn(a))) for a in angles]
    targets.append(Target("E20", "ElbowLeft", tuple(turn(20, (0, 0, 1)))))
    return Database(joints, targets, "fitted")


def angle_deltas(database, vertices=50, seed=1, noise=0.0):
    """Key offsets proportional to each example's angle (smooth in the pose), plus noise."""
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(vertices, 3))
    angles = [np.degrees(qn.angle(t.rotation)) for t in database.targets]
    clean = np.stack([a / 100.0 * direction for a in angles])
    return clean + noise * rng.normal(size=clean.shape)


REGIONS = {"ShoulderLeft": np.ones(50), "ElbowLeft": np.ones(50)}


def rest_rotations(database, **poses):
    return dict({j.name: tuple(qn.IDENTITY) for j in database.joints}, **poses)


def loo_mm(database, deltas, without):
    errors = fidelity.joint_loo_errors(database, "ShoulderLeft", deltas, REGIONS["ShoulderLeft"], without)
    return float(np.mean(list(errors.values()))) * 1000.0


# Distinct example angles (at least 6 degrees apart), and a width relative to their spacing.
example_angles = st.lists(st.integers(1, 15), min_size=1, max_size=5, unique=True).map(
    lambda steps: sorted(6.0 * s for s in steps))
width_factor = st.floats(0.5, 4.0)


def width_for(angles, factor):
    q = np.array([turn(a) for a in angles])
    spacing = qn.pose_distance(q[:, None], q[None]) if len(q) > 1 else np.array([[qn.pose_distance(q[0], qn.IDENTITY)]])
    return factor * float(np.max(spacing) or qn.pose_distance(q[0], qn.IDENTITY))


@given(example_angles, width_factor)
def test_rbf_without_regularisation_is_exact_at_each_example_and_zero_at_rest(angles, factor):
    examples = np.array([turn(a) for a in angles])
    width = width_for(angles, factor)
    at_examples = np.array([kernels.rbf_ratios(q, examples, width) for q in examples])
    assert np.allclose(at_examples, np.eye(len(angles)), atol=1e-6)
    assert np.allclose(kernels.rbf_ratios(qn.IDENTITY, examples, width), 0.0, atol=1e-6)


@given(example_angles, width_factor, st.sampled_from(kernels.RBF_REGULARISATIONS),
       st.floats(0.0, 170.0), st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)))
def test_rbf_ratios_are_finite_and_continuous_in_the_pose(angles, factor, regularisation, degrees, axis):
    if np.linalg.norm(axis) < 0.1:
        axis = (0.0, 1.0, 0.0)
    examples = np.array([turn(a) for a in angles])
    width = width_for(angles, factor)
    step = 1e-6  # radians
    here = kernels.rbf_ratios(turn(degrees, axis), examples, width, regularisation)
    near = kernels.rbf_ratios(qn.from_axis_angle(axis, np.radians(degrees) + step), examples, width, regularisation)
    assert np.all(np.isfinite(here))
    # |d phi / d theta| <= (pi / 2) / width, so each ratio moves at most this much:
    a = kernels.rbf_coefficients(examples, width, regularisation)
    bound = np.pi / 2 / width * step * np.sum(np.abs(a), axis=0)
    assert np.all(np.abs(near - here) <= bound * 1.01 + 1e-12)


@pytest.mark.parametrize("regularisation", kernels.RBF_REGULARISATIONS)
def test_rbf_coefficients_solve_the_regularised_kernel_system(regularisation):
    examples = np.array([turn(a) for a in UNEVEN])
    points = np.vstack([qn.IDENTITY, examples])  # the rest pose is example 0
    phi = np.exp(-qn.pose_distance(points[:, None], points[None]) / 0.1)
    a = kernels.rbf_coefficients(examples, 0.1, regularisation)
    indicator = np.vstack([np.zeros((1, 5)), np.eye(5)])
    assert a.shape == (6, 5) and np.allclose((phi + regularisation * np.eye(6)) @ a, indicator, atol=1e-9)
    assert np.allclose(kernels.rbf_ratios(turn(33), examples, 0.1, regularisation),
                       np.exp(-qn.pose_distance(turn(33), points) / 0.1) @ a)


@pytest.mark.parametrize("width", [0.02, 0.1, 0.5])
def test_regularisation_shrinks_the_ratios(width):
    examples = np.array([turn(a) for a in UNEVEN])
    own = []
    for regularisation in (0.0, 1e-3, 1e-2, 1e-1, 1.0):
        own.append([kernels.rbf_ratios(q, examples, width, regularisation)[k] for k, q in enumerate(examples)])
    own = np.array(own)
    assert np.allclose(own[0], 1.0, atol=1e-6)
    assert np.all(np.diff(own, axis=0) < 0)  # each example's own ratio falls as lambda grows
    everywhere = [kernels.rbf_ratios(turn(a), examples, width, 1e6) for a in (0, 25, 60, 90)]
    assert np.max(np.abs(everywhere)) < 1e-5  # and a huge lambda leaves next to nothing


def test_rbf_database_ratios_per_joint_and_held_out():
    database = uneven_database()
    fits = {"ShoulderLeft": (0.1, 0.0)}
    at = rest_rotations(database, ShoulderLeft=tuple(turn(40)))
    r = kernels.rbf_database_ratios(database, at, fits)
    assert np.allclose(r, [0, 0, 1, 0, 0, 0], atol=1e-9)  # ElbowLeft has no fit: 0
    held = kernels.rbf_database_ratios(database, at, fits, held_out=2)
    examples = np.array([turn(a) for a in UNEVEN if a != 40])
    assert held[2] == 0.0
    assert np.allclose(held[[0, 1, 3, 4]], kernels.rbf_ratios(turn(40), examples, 0.1))


def brute_force_rbf(database, deltas):
    scores = {}
    for width in kernels.rbf_widths(database, "ShoulderLeft"):
        for regularisation in kernels.RBF_REGULARISATIONS:
            fits = {"ShoulderLeft": (width, regularisation)}
            scores[(width, regularisation)] = loo_mm(
                database, deltas, lambda k, rotations, fits=fits: kernels.rbf_database_ratios(database, rotations, fits, k))
    return scores


def test_rbf_widths_span_the_examples():
    database = uneven_database()
    widths = kernels.rbf_widths(database, "ShoulderLeft")
    off = fidelity.example_differences(database, "ShoulderLeft")
    assert len(widths) == 16 and np.all(np.diff(widths) > 0)
    assert widths[0] == pytest.approx(0.5 * qn.pose_distance(turn(10), turn(18)))  # the closest pair
    assert widths[-1] == pytest.approx(16 * qn.pose_distance(turn(10), turn(70)))
    assert off.size == 20 and fidelity.example_differences(database, "ElbowLeft").size == 0


def test_fit_rbf_takes_the_least_leave_one_out_error_a_wide_kernel_for_smooth_shapes():
    database = uneven_database()
    deltas = angle_deltas(database)
    fit = kernels.fit_rbf(database, deltas, REGIONS)
    shoulder = fit["ShoulderLeft"]
    scores = brute_force_rbf(database, deltas)
    assert shoulder["error_mm"] == pytest.approx(min(scores.values()))
    assert scores[(shoulder["width"], shoulder["regularisation"])] == pytest.approx(shoulder["error_mm"])
    # Offsets smooth in the pose: the widest (near-polynomial) kernel, kept exact, far better
    # than any of mode fitted's Shepard powers.
    assert shoulder["width"] == kernels.rbf_widths(database, "ShoulderLeft")[-1]
    assert shoulder["regularisation"] == 0.0
    shepard = fidelity.auto_powers(database, deltas, REGIONS)["ShoulderLeft"]["error_mm"]
    assert shoulder["error_mm"] < 0.1 * shepard
    assert fit["ElbowLeft"] == {"width": 0.05, "regularisation": 0.0, "error_mm": None}  # one example


def test_fit_rbf_regularises_noisy_shapes():
    database = uneven_database()
    deltas = angle_deltas(database, noise=0.1)
    shoulder = kernels.fit_rbf(database, deltas, REGIONS)["ShoulderLeft"]
    assert shoulder["regularisation"] > 0.0
    assert shoulder["error_mm"] == pytest.approx(min(brute_force_rbf(database, deltas).values()))


def test_fit_rbf_ties_go_to_the_smallest_width_and_regularisation():
    database = uneven_database()
    shoulder = kernels.fit_rbf(database, np.zeros((6, 50, 3)), REGIONS)["ShoulderLeft"]  # every choice exact
    assert shoulder == {"width": kernels.rbf_widths(database, "ShoulderLeft")[0], "regularisation": 0.0, "error_mm": 0.0}


def test_fit_rbf_scores_a_singular_kernel_as_unusable():
    database = uneven_database(angles=(20, 20, 40))  # duplicate examples: Phi singular without lambda
    shoulder = kernels.fit_rbf(database, angle_deltas(database), REGIONS)["ShoulderLeft"]
    assert np.isfinite(shoulder["error_mm"]) and shoulder["regularisation"] > 0.0
    assert shoulder["width"] in kernels.rbf_widths(database, "ShoulderLeft")


@given(st.floats(0.0, 170.0), st.sampled_from((0.01, 0.05, 0.2)), st.sampled_from(fidelity.POWERS))
def test_scales_of_one_are_mode_fitted_exactly(degrees, threshold, power):
    examples = np.array([turn(a) for a in UNEVEN])
    pose = turn(degrees, (0.3, 1.0, 0.2))
    scaled = kernels.scaled_fitted_ratios(pose, examples, np.ones(len(UNEVEN)), threshold, power)
    plain = ratios.fitted_ratios(qn.pose_distance(pose, examples), qn.pose_distance(pose, qn.IDENTITY), threshold, power)
    assert np.array_equal(scaled, plain)
    s = np.array([0.5, 1.0, 2.0, 1.0, 1.41])
    assert np.array_equal(kernels.scaled_fitted_ratios(pose, examples, s, threshold, power),
                          ratios.fitted_ratios(qn.pose_distance(pose, examples) * s, qn.pose_distance(pose, qn.IDENTITY),
                                               threshold, power))


@given(st.floats(0.0, 170.0), st.sampled_from(fidelity.POWERS))
def test_scaled_database_ratios_with_scales_of_one_are_the_fitted_database(degrees, power):
    database = fits.with_power(uneven_database(), power)
    at = rest_rotations(database, ShoulderLeft=tuple(turn(degrees)), ElbowLeft=tuple(turn(degrees / 2, (0, 0, 1))))
    ones = np.ones(len(database.targets))
    assert np.allclose(kernels.scaled_database_ratios(database, at, ones, power), database.evaluate(at).ratios,
                       rtol=1e-12, atol=1e-12)
    assert np.allclose(kernels.scaled_database_ratios(database, at, ones, power, held_out=1),
                       fidelity.ratios_without(database, 1, at), rtol=1e-12, atol=1e-12)


@given(st.floats(0.5, 89.5), st.sampled_from((0.5, 1.0, 2.0)))
def test_scaled_ratios_are_continuous_in_the_pose(degrees, power):
    examples = np.array([turn(a) for a in UNEVEN])
    s = np.array([0.5, 2.0, 1.0, 0.71, 1.41])
    here = kernels.scaled_fitted_ratios(turn(degrees), examples, s, 0.05, power)
    near = kernels.scaled_fitted_ratios(qn.from_axis_angle((0, 1, 0), np.radians(degrees) + 1e-9), examples, s, 0.05, power)
    assert np.all(np.isfinite(here)) and np.max(np.abs(near - here)) < 1e-3


def scaled_loo_mm(database, deltas, scales, power):
    return loo_mm(database, deltas, lambda k, rotations: kernels.scaled_database_ratios(database, rotations, scales, power, k))


def test_fit_scales_lowers_the_leave_one_out_error_on_uneven_examples():
    database = uneven_database()
    deltas = angle_deltas(database) ** 2  # curved in the angle: no Shepard blend is exact
    scales, joints = kernels.fit_scales(database, deltas, REGIONS, 0.5)
    shoulder = joints["ShoulderLeft"]
    assert shoulder["start_error_mm"] == pytest.approx(scaled_loo_mm(database, deltas, np.ones(6), 0.5))
    assert shoulder["error_mm"] == pytest.approx(scaled_loo_mm(database, deltas, scales, 0.5))
    assert shoulder["error_mm"] < 0.95 * shoulder["start_error_mm"]
    assert set(scales[:5]) <= set(kernels.SCALES) and np.any(scales[:5] != 1.0)
    assert scales[5] == 1.0 and joints["ElbowLeft"] == {"error_mm": None, "start_error_mm": None}
    # coordinate descent has settled: no single candidate change lowers the error further
    for k in range(5):
        for value in kernels.SCALES:
            trial = scales.copy()
            trial[k] = value
            assert scaled_loo_mm(database, deltas, trial, 0.5) >= shoulder["error_mm"] * (1 - 1e-9)


@settings(max_examples=20)
@given(st.integers(0, 10_000), st.sampled_from((0.5, 2.0)))
def test_fit_scales_is_never_worse_than_all_ones(seed, power):
    database = uneven_database()
    deltas = np.random.default_rng(seed).normal(size=(6, 50, 3)) * 0.01
    scales, joints = kernels.fit_scales(database, deltas, REGIONS, power, sweeps=1)
    shoulder = joints["ShoulderLeft"]
    assert shoulder["error_mm"] <= shoulder["start_error_mm"]
    assert (shoulder["error_mm"] < shoulder["start_error_mm"]) == bool(np.any(scales != 1.0))


def test_fit_scales_keeps_one_where_nothing_improves():
    database = uneven_database()
    scales, joints = kernels.fit_scales(database, np.zeros((6, 50, 3)), REGIONS, 0.5)
    assert np.all(scales == 1.0) and joints["ShoulderLeft"] == {"error_mm": 0.0, "start_error_mm": 0.0}
