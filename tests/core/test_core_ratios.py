"""Blend ratios: the published ('paper') formula and its continuous ('smooth') variant."""
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from kimono_addon.core import ratios

THRESHOLD = 0.05
distance = st.floats(min_value=0.0, max_value=0.2, allow_nan=False, allow_infinity=False)
distances = st.lists(distance, min_size=1, max_size=8).map(np.array)
# The modes blend_ratios computes from the examples' differences alone (fitted needs the rest
# pose's as well: its tests are at the end).
BLEND_MODES = [m for m in ratios.MODES if m != "fitted"]
modes = st.sampled_from(BLEND_MODES)
fallbacks = st.sampled_from(ratios.FALLBACKS)


def paper_by_hand(d, c):
    """The issue's formula, written out literally."""
    similar = [k for k, dk in enumerate(d) if dk <= c]
    beta = [0.0] * len(d)
    if len(similar) == 1:
        beta[similar[0]] = 1.0
    elif len(similar) >= 2:
        s = sum(d[m] for m in similar)
        if s == 0:
            for k in similar:
                beta[k] = 1.0 / len(similar)
        else:
            denominator = sum(s - d[m] for m in similar)
            for k in similar:
                beta[k] = (s - d[k]) / denominator
    return np.array(beta)


# --- properties shared by both modes -------------------------------------------------------


@given(distances, modes, fallbacks)
def test_ratios_in_unit_interval_and_sum_to_one_when_used(d, mode, fallback):
    r = ratios.blend_ratios(d, THRESHOLD, mode, fallback)
    assert r.shape == d.shape
    assert np.all(np.isfinite(r))
    assert np.all(r >= 0.0) and np.all(r <= 1.0 + 1e-12)
    if np.any(d <= THRESHOLD) or fallback == "nearest":
        assert r.sum() == pytest.approx(1.0)
    elif mode == "smooth":
        # Fallback rest: beyond the threshold smooth hands its share to the rest shape gradually
        # (all of it by twice the threshold), as documented, instead of dropping to 0 at once.
        assert r.sum() == pytest.approx(ratios.rest_fade(float(d.min()), THRESHOLD))
        assert r.sum() < 1.0
    else:
        assert np.all(r == 0.0)


@given(distances, modes, fallbacks)
def test_zero_outside_the_similar_set(d, mode, fallback):
    r = ratios.blend_ratios(d, THRESHOLD, mode, fallback)
    if mode == "smooth":
        # smooth looks as far as its reach, which grows past the threshold with the nearest
        # example (that is what keeps it continuous).
        assert np.all(r[d > ratios.reach(float(d.min()), THRESHOLD)] == 0.0)
    elif np.any(d <= THRESHOLD):
        assert np.all(r[d > THRESHOLD] == 0.0)


@given(distances, modes, fallbacks, st.randoms(use_true_random=False))
def test_order_independence(d, mode, fallback, random):
    assume(len(set(d.tolist())) == len(d) or fallback == "rest" or np.any(d <= THRESHOLD))
    permutation = np.array(random.sample(range(len(d)), len(d)))
    r = ratios.blend_ratios(d, THRESHOLD, mode, fallback)
    permuted = ratios.blend_ratios(d[permutation], THRESHOLD, mode, fallback)
    np.testing.assert_allclose(permuted, r[permutation], atol=1e-12)


@pytest.mark.parametrize("mode", BLEND_MODES)
def test_no_similar_example_fallbacks(mode):
    d = np.array([0.3, 0.1, 0.2])
    np.testing.assert_array_equal(ratios.blend_ratios(d, THRESHOLD, mode, "nearest"), [0, 1, 0])
    np.testing.assert_array_equal(ratios.blend_ratios(d, THRESHOLD, mode, "rest"), [0, 0, 0])


@pytest.mark.parametrize("mode", BLEND_MODES)
def test_threshold_is_inclusive(mode):
    np.testing.assert_array_equal(ratios.blend_ratios([0.05, 0.2], 0.05, mode, "rest"), [1.0, 0.0])


@pytest.mark.parametrize("mode", BLEND_MODES)
@pytest.mark.parametrize("fallback", ratios.FALLBACKS)
def test_no_examples(mode, fallback):
    assert ratios.blend_ratios(np.zeros(0), THRESHOLD, mode, fallback).shape == (0,)


def test_bad_mode_and_fallback():
    with pytest.raises(ValueError, match="mode"):
        ratios.blend_ratios([0.0], THRESHOLD, "linear")
    with pytest.raises(ValueError, match="fallback"):
        ratios.blend_ratios([1.0], THRESHOLD, "paper", "zero")
    with pytest.raises(ValueError, match="fallback"):
        ratios.blend_ratios([1.0], THRESHOLD, "smooth", "zero")


# --- paper ------------------------------------------------------------------------------------


@given(distances)
def test_paper_matches_the_formula(d):
    np.testing.assert_allclose(ratios.paper_ratios(d, THRESHOLD, "rest"), paper_by_hand(d.tolist(), THRESHOLD), atol=1e-12)


@given(st.lists(st.floats(min_value=1e-6, max_value=THRESHOLD), min_size=2, max_size=8).map(np.array))
def test_paper_closed_form(d):
    # beta_k = (S - D_k) / ((n - 1) S) when every example is similar
    s = d.sum()
    np.testing.assert_allclose(ratios.paper_ratios(d, THRESHOLD), (s - d) / ((len(d) - 1) * s), rtol=1e-12)


def test_paper_exact_cases():
    # n = 1: the one similar example gets everything, however far within the threshold it is
    np.testing.assert_array_equal(ratios.paper_ratios([0.04, 0.5], THRESHOLD), [1.0, 0.0])
    # n = 2: beta_1 = D_2 / S
    np.testing.assert_allclose(ratios.paper_ratios([0.01, 0.03, 0.5], THRESHOLD), [0.75, 0.25, 0.0])
    # n = 3: S = 0.06, beta = (0.05, 0.04, 0.03) / 0.12
    np.testing.assert_allclose(ratios.paper_ratios([0.01, 0.02, 0.03], THRESHOLD), [5 / 12, 4 / 12, 3 / 12])


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_paper_at_an_examples_own_pose_gives_one_over_n_minus_one(n):
    # D_k = 0 so beta_k = S / ((n - 1) S): the paper's formula does not reproduce the example
    # exactly once another is similar (one reason the 'smooth' mode exists).
    d = np.linspace(0.0, 0.04, n)
    r = ratios.paper_ratios(d, THRESHOLD)
    assert r[0] == pytest.approx(1.0 / (n - 1))
    assert r.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_paper_all_at_the_input_pose_share_equally(n):
    np.testing.assert_allclose(ratios.paper_ratios(np.r_[np.zeros(n), 0.3], THRESHOLD), np.r_[np.full(n, 1.0 / n), 0.0])


def test_paper_jumps_when_an_example_crosses_the_threshold():
    # Example 1 at D = 0.01 alone has ratio 1; the moment example 2 enters the similar set at
    # D = c it takes (S - c) / S ... and example 1 drops to c / S: a jump of the blend.
    outside = ratios.paper_ratios([0.01, THRESHOLD + 1e-9], THRESHOLD)
    inside = ratios.paper_ratios([0.01, THRESHOLD], THRESHOLD)
    assert outside[0] == 1.0
    assert inside[0] == pytest.approx(THRESHOLD / (THRESHOLD + 0.01))
    assert np.abs(outside - inside).max() > 0.1


# --- smooth -----------------------------------------------------------------------------------


@given(distances, st.integers(min_value=0, max_value=7))
def test_smooth_is_exactly_one_at_an_examples_own_pose(d, k):
    k %= len(d)
    d = d.copy()
    d[k] = 0.0
    assume(np.count_nonzero(d == 0.0) == 1)
    r = ratios.smooth_ratios(d, THRESHOLD)
    assert r[k] == 1.0
    assert r.sum() == 1.0


def test_smooth_exact_cases():
    # w = ((c - D) / (c D))^2: D = 0.01 -> 80^2, D = 0.02 -> 30^2, D = 0.05 -> 0
    np.testing.assert_allclose(ratios.smooth_ratios([0.01, 0.02, 0.05, 0.3], THRESHOLD), [6400 / 7300, 900 / 7300, 0, 0])
    np.testing.assert_array_equal(ratios.smooth_ratios([0.0, 0.0, 0.01], THRESHOLD), [0.5, 0.5, 0.0])
    np.testing.assert_array_equal(ratios.smooth_ratios([0.03], THRESHOLD), [1.0])
    # every similar example exactly on the threshold: shared equally
    np.testing.assert_array_equal(ratios.smooth_ratios([THRESHOLD, THRESHOLD, 1.0], THRESHOLD), [0.5, 0.5, 0.0])


@given(st.lists(st.floats(min_value=0.0, max_value=1e-150), min_size=1, max_size=4), distances)
def test_smooth_with_tiny_distances_stays_finite(tiny, others):
    d = np.r_[tiny, others]
    r = ratios.smooth_ratios(d, THRESHOLD)
    assert np.all(np.isfinite(r))
    assert r.sum() == pytest.approx(1.0)


@st.composite
def interior_distances(draw):
    """Distances with at least one example well inside the threshold, and a small nudge of them.

    Only one example may be near D = 0: sqrt(D) is a metric on rotations (half the angle
    between), so two distinct examples cannot both be close to the input pose.
    """
    d = np.array(draw(st.lists(st.floats(min_value=1e-3, max_value=0.1), min_size=1, max_size=6)))
    d[0] = draw(st.floats(min_value=0.0, max_value=0.8 * THRESHOLD))
    nudge = np.array(draw(st.lists(st.floats(min_value=-1.0, max_value=1.0), min_size=len(d), max_size=len(d))))
    return d, nudge


@given(interior_distances())
def test_smooth_is_continuous_inside_the_threshold(case):
    d, nudge = case
    eps = 1e-9
    moved = np.maximum(d + eps * nudge, 0.0)
    change = np.abs(ratios.smooth_ratios(moved, THRESHOLD) - ratios.smooth_ratios(d, THRESHOLD)).max()
    # Lipschitz in D with a constant bounded once only one example is near its own pose; with D
    # nudged by 1e-9 the ratios move by far less than a visible amount.
    assert change < 1e-4


@st.composite
def examples_and_pose(draw):
    from kimono_addon.core import quaternion as qn

    def rotation():
        axis = np.array(draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
        if np.linalg.norm(axis) < 0.1:
            axis = np.array([0.0, 0.0, 1.0])
        return qn.from_axis_angle(axis, draw(st.floats(0.0, 0.6)))

    examples = [rotation() for _ in range(draw(st.integers(1, 5)))]
    start = examples[draw(st.integers(0, len(examples) - 1))] if draw(st.booleans()) else rotation()
    step = rotation()
    return np.array(examples), start, step


@given(examples_and_pose())
def test_smooth_is_continuous_in_the_pose(case):
    from kimono_addon.core import quaternion as qn

    examples, start, step = case
    assume(all(qn.pose_distance(a, b) > 1e-4 for i, a in enumerate(examples) for b in examples[:i]))
    d0 = qn.pose_distance(start, examples)
    assume(d0.min() < 0.8 * THRESHOLD)
    # a tiny rotation away from the input pose, along 'step''s axis
    tiny = qn.from_axis_angle(step[1:] if np.linalg.norm(step[1:]) > 1e-6 else [1, 0, 0], 1e-7)
    d1 = qn.pose_distance(qn.multiply(start, tiny), examples)
    change = np.abs(ratios.smooth_ratios(d1, THRESHOLD) - ratios.smooth_ratios(d0, THRESHOLD)).max()
    assert change < 1e-3


def test_smooth_is_continuous_as_an_example_crosses_the_threshold():
    base = [0.01]
    before = ratios.smooth_ratios(base + [THRESHOLD + 1e-9], THRESHOLD)
    at = ratios.smooth_ratios(base + [THRESHOLD], THRESHOLD)
    after = ratios.smooth_ratios(base + [THRESHOLD - 1e-9], THRESHOLD)
    np.testing.assert_allclose(before, at, atol=1e-12)
    np.testing.assert_allclose(after, at, atol=1e-9)
    # ... which paper does not: see test_paper_jumps_when_an_example_crosses_the_threshold
    sweep = np.linspace(THRESHOLD - 1e-3, THRESHOLD + 1e-3, 201)
    curve = np.array([ratios.smooth_ratios([0.01, x], THRESHOLD)[0] for x in sweep])
    paper = np.array([ratios.paper_ratios([0.01, x], THRESHOLD)[0] for x in sweep])
    assert np.abs(np.diff(curve)).max() < 1e-4
    assert np.abs(np.diff(paper)).max() > 0.1


def test_smooth_approaches_one_near_an_examples_own_pose():
    for eps in (1e-3, 1e-5, 1e-8):
        assert ratios.smooth_ratios([eps, 0.02, 0.03], THRESHOLD)[0] > 1.0 - 40 * eps**2 / 0.02**2 - 1e-12
    assert ratios.smooth_ratios([1e-8, 0.02, 0.03], THRESHOLD)[0] == pytest.approx(1.0, abs=1e-10)


@given(examples_and_pose(), st.sampled_from(ratios.FALLBACKS))
def test_smooth_is_continuous_in_the_pose_everywhere(case, fallback):
    # Far from every example too: the reach follows the nearest, so no fallback switches.
    from kimono_addon.core import quaternion as qn

    examples, start, step = case
    assume(all(qn.pose_distance(a, b) > 1e-4 for i, a in enumerate(examples) for b in examples[:i]))
    far = qn.multiply(start, qn.from_axis_angle(step[1:] if np.linalg.norm(step[1:]) > 1e-6 else [1, 0, 0], 1.2))
    tiny = qn.from_axis_angle([0.3, -0.5, 0.8], 1e-7)
    d0 = qn.pose_distance(far, examples)
    d1 = qn.pose_distance(qn.multiply(far, tiny), examples)
    assume(d0.min() > 1e-4)
    change = np.abs(ratios.smooth_ratios(d1, THRESHOLD, fallback) - ratios.smooth_ratios(d0, THRESHOLD, fallback)).max()
    assert change < 1e-3


def test_smooth_cross_fades_between_two_far_examples():
    # Sweeping from example A's side to B's, both far outside the threshold: paper's nearest
    # fallback switches at once, smooth passes through 0.5 without a jump.
    sweep = np.linspace(0.3, 0.5, 401)
    curve = np.array([ratios.smooth_ratios([x, 0.8 - x], THRESHOLD)[0] for x in sweep])
    paper = np.array([ratios.paper_ratios([x, 0.8 - x], THRESHOLD)[0] for x in sweep])
    assert np.abs(np.diff(curve)).max() < 0.02 and np.abs(np.diff(paper)).max() == 1.0
    assert curve[200] == pytest.approx(0.5) and curve[0] > 0.95 and curve[-1] < 0.05 and np.all(np.diff(curve) <= 0)


@given(st.lists(st.floats(min_value=1e-6, max_value=1.0), min_size=1, max_size=6))
def test_smooth_rest_fades_to_the_rest_shape(d):
    d = np.array(d)
    nearest_way, rest_way = ratios.smooth_ratios(d, THRESHOLD), ratios.smooth_ratios(d, THRESHOLD, "rest")
    fade = ratios.rest_fade(d.min(), THRESHOLD)
    np.testing.assert_allclose(rest_way, nearest_way * fade, atol=1e-15)
    assert np.sum(rest_way) == pytest.approx(fade)
    assert (fade == 1.0) == (d.min() <= THRESHOLD) and (fade == 0.0) == (d.min() >= 2 * THRESHOLD)


@given(st.lists(st.floats(min_value=1e-6, max_value=0.2), min_size=1, max_size=6), st.floats(1e-6, 0.5 * THRESHOLD))
def test_smooth_near_an_example_is_the_plain_shepard_blend(others, nearest):
    # Within half the threshold of an example, the reach is the threshold itself.
    d = np.array([nearest] + others)
    similar = d <= THRESHOLD
    w = np.where(similar, ((THRESHOLD - d) / (THRESHOLD * d)) ** 2, 0.0)
    np.testing.assert_allclose(ratios.smooth_ratios(d, THRESHOLD), w / w.sum(), rtol=1e-9, atol=1e-12)



# --- fitted -----------------------------------------------------------------------------------

@given(st.lists(st.floats(min_value=0.0, max_value=1.0), min_size=1, max_size=6), st.floats(0.0, 1.0),
       st.floats(0.25, 4.0))
def test_fitted_ratios_leave_the_rest_to_the_rest_shape(d, rest, power):
    r = ratios.fitted_ratios(d, rest, THRESHOLD, power)
    assert np.all(r >= 0.0) and r.sum() <= 1.0 + 1e-12
    # the rest share is what the rest pose's weight takes; nothing when an example is exact
    if min(d) == 0.0 and rest > 0.0:
        assert r.sum() == pytest.approx(1.0)


def test_fitted_is_exact_at_the_rest_pose_and_at_each_example():
    np.testing.assert_array_equal(ratios.fitted_ratios([0.01, 0.03], 0.0, THRESHOLD), [0.0, 0.0])
    np.testing.assert_array_equal(ratios.fitted_ratios([0.0, 0.03], 0.01, THRESHOLD), [1.0, 0.0])


def test_fitted_with_power_2_and_a_far_rest_pose_is_smooth():
    d = [0.01, 0.02, 0.3]
    np.testing.assert_allclose(ratios.fitted_ratios(d, 5.0, THRESHOLD, 2.0), ratios.smooth_ratios(d, THRESHOLD), atol=1e-15)


def test_fitted_is_continuous_as_the_arm_leaves_the_rest_pose():
    # From the rest pose towards an example 0.02 away (D in half-angle squared along a line).
    half = np.linspace(0.0, np.sqrt(0.02), 2001)
    curve = np.array([ratios.fitted_ratios([(np.sqrt(0.02) - h) ** 2], h ** 2, THRESHOLD, 0.5)[0] for h in half])
    assert curve[0] == 0.0 and curve[-1] == 1.0 and np.abs(np.diff(curve)).max() < 0.01


def test_blend_ratios_points_fitted_to_its_own_function():
    with pytest.raises(ValueError, match="fitted_ratios"):
        ratios.blend_ratios([0.1], THRESHOLD, "fitted")


@given(st.lists(st.floats(min_value=1e-9, max_value=4.0), min_size=1, max_size=6), st.floats(1e-9, 4.0),
       st.sampled_from([1e-6, 0.05, 1.0, 1e3, 1e6]), st.sampled_from([0.05, 1.0, 2.0, 30.0, 100.0]))
def test_fitted_stays_finite_at_every_threshold_and_power_the_limits_allow(d, rest, threshold, power):
    # A reach of 1e6 raised to the power 100 overflows a float: the weights are scaled first.
    r = ratios.fitted_ratios(d, rest, threshold, power)
    assert np.all(np.isfinite(r)) and np.all(r >= 0) and r.sum() <= 1 + 1e-9


def test_fitted_at_the_largest_threshold_and_power_leans_on_the_nearest():
    r = ratios.fitted_ratios([0.1, 0.2, 0.3], 0.05, 1e6, 100.0)
    assert np.all(np.isfinite(r)) and r[0] > r[1] > r[2] and r.sum() < 1e-20  # the rest pose, far nearer, takes all
    r = ratios.fitted_ratios([0.05, 0.2, 0.3], 0.1, 1e6, 100.0)
    assert r[0] == pytest.approx(1.0) and r[1] < 1e-50
