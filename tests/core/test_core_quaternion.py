"""Quaternions (w, x, y, z), Euler conversion and the Lee et al. 2002 pose difference."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import quaternion as qn
from kimono_addon.core.quaternion import QuaternionError

component = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False, allow_infinity=False)


@st.composite
def unit_quaternions(draw):
    q = np.array(draw(st.lists(component, min_size=4, max_size=4)), dtype=float)
    if np.linalg.norm(q) < 0.1:
        q = q + qn.IDENTITY
    return q / np.linalg.norm(q)


angles = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)
scales = st.floats(min_value=0.05, max_value=20.0)


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def same_rotation(a, b, tol=1e-9):
    return abs(abs(float(np.dot(qn.as_unit(a), qn.as_unit(b)))) - 1.0) < tol


# Blender's convention: the order names the axes in the order they are applied, so the matrix is
# the product right to left ('XYZ' -> Rz @ Ry @ Rx).
HAND_MATRICES = {
    "XYZ": lambda x, y, z: rz(z) @ ry(y) @ rx(x),
    "XZY": lambda x, y, z: ry(y) @ rz(z) @ rx(x),
    "YXZ": lambda x, y, z: rz(z) @ rx(x) @ ry(y),
    "YZX": lambda x, y, z: rx(x) @ rz(z) @ ry(y),
    "ZXY": lambda x, y, z: ry(y) @ rx(x) @ rz(z),
    "ZYX": lambda x, y, z: rx(x) @ ry(y) @ rz(z),
}


# --- Euler angles --------------------------------------------------------------------------


@pytest.mark.parametrize("order", qn.EULER_ORDERS)
def test_from_euler_matches_hand_computed_matrix(order):
    x, y, z = 0.3, -1.1, 2.0
    expected = HAND_MATRICES[order](x, y, z)
    np.testing.assert_allclose(qn.to_matrix(qn.from_euler([x, y, z], order)), expected, atol=1e-12)


@pytest.mark.parametrize("order", qn.EULER_ORDERS)
@settings(max_examples=25)
@given(x=angles, y=angles, z=angles)
def test_from_euler_matches_hand_computed_matrix_everywhere(order, x, y, z):
    q = qn.from_euler([x, y, z], order)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(qn.to_matrix(q), HAND_MATRICES[order](x, y, z), atol=1e-12)


def test_from_euler_single_axis_values():
    np.testing.assert_allclose(qn.from_euler([math.pi / 2, 0, 0]), [math.sqrt(0.5), math.sqrt(0.5), 0, 0], atol=1e-15)
    np.testing.assert_allclose(qn.from_euler([0, math.pi / 2, 0]), [math.sqrt(0.5), 0, math.sqrt(0.5), 0], atol=1e-15)
    np.testing.assert_allclose(qn.from_euler([0, 0, math.pi / 2]), [math.sqrt(0.5), 0, 0, math.sqrt(0.5)], atol=1e-15)
    np.testing.assert_allclose(qn.from_euler([0, 0, 0], "ZYX"), qn.IDENTITY)


def test_from_euler_xyz_applies_x_first():
    # 90 deg about X then 90 deg about Z: the Y axis goes to +Z (by X), which Z leaves alone.
    m = qn.to_matrix(qn.from_euler([math.pi / 2, 0, math.pi / 2], "XYZ"))
    np.testing.assert_allclose(m @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    # ... while the X axis is left by X and turned to +Y by Z.
    np.testing.assert_allclose(m @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_from_euler_order_is_case_insensitive():
    np.testing.assert_allclose(qn.from_euler([0.1, 0.2, 0.3], "zxy"), qn.from_euler([0.1, 0.2, 0.3], "ZXY"))


@pytest.mark.parametrize("order", ["XXY", "XY", "", "ABC", "XYZW"])
def test_from_euler_rejects_bad_order(order):
    with pytest.raises(QuaternionError, match="order"):
        qn.from_euler([0.0, 0.0, 0.0], order)


@pytest.mark.parametrize("values", [[0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, float("nan"), 0.0], [float("inf"), 0, 0]])
def test_from_euler_rejects_bad_angles(values):
    with pytest.raises(QuaternionError):
        qn.from_euler(values)


# --- matrices --------------------------------------------------------------------------------


@given(unit_quaternions())
def test_to_matrix_is_a_rotation(q):
    m = qn.to_matrix(q)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(m) == pytest.approx(1.0)


@given(unit_quaternions())
def test_matrix_round_trip(q):
    back = qn.from_matrix(qn.to_matrix(q))
    assert back[0] >= 0.0
    assert np.linalg.norm(back) == pytest.approx(1.0)
    assert same_rotation(back, q)
    np.testing.assert_allclose(qn.to_matrix(back), qn.to_matrix(q), atol=1e-12)


@pytest.mark.parametrize(
    "q",
    [
        [1, 0, 0, 0],
        [0, 1, 0, 0],  # 180 deg turns: w = 0, each branch of Shepperd's method
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [0, 1, 1, 0],
        [0.001, 0, 0.6, 0.8],
    ],
)
def test_matrix_round_trip_half_turns(q):
    back = qn.from_matrix(qn.to_matrix(q))
    assert same_rotation(back, q)


def test_to_matrix_stack_and_non_unit_input():
    qs = np.array([[2.0, 0, 0, 0], [0, 3.0, 0, 0]])
    ms = qn.to_matrix(qs)
    assert ms.shape == (2, 3, 3)
    np.testing.assert_allclose(ms[0], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(ms[1], np.diag([1.0, -1.0, -1.0]), atol=1e-15)


@given(unit_quaternions(), unit_quaternions())
def test_multiply_composes_like_matrices(a, b):
    np.testing.assert_allclose(qn.to_matrix(qn.multiply(a, b)), qn.to_matrix(a) @ qn.to_matrix(b), atol=1e-12)


@given(unit_quaternions())
def test_conjugate_is_inverse(q):
    np.testing.assert_allclose(qn.multiply(q, qn.conjugate(q)), qn.IDENTITY, atol=1e-12)


# --- log and angle ----------------------------------------------------------------------------


def test_log_exact_values():
    np.testing.assert_allclose(qn.log(qn.IDENTITY), [0, 0, 0])
    np.testing.assert_allclose(qn.log(qn.from_axis_angle([0, 0, 1], 1.0)), [0, 0, 0.5], atol=1e-15)
    np.testing.assert_allclose(qn.log(qn.from_axis_angle([1, 0, 0], -2.0)), [-1.0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(qn.log([0.0, 0.0, 1.0, 0.0]), [0, math.pi / 2, 0], atol=1e-15)
    assert qn.angle(qn.from_axis_angle([1, 1, 0], 0.7)) == pytest.approx(0.7)


@given(st.floats(min_value=0.0, max_value=math.pi), unit_quaternions())
def test_log_is_half_angle_times_axis(radians, axis_source):
    axis = axis_source[1:]
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([0.0, 0.0, 1.0])
    axis = axis / np.linalg.norm(axis)
    q = qn.from_axis_angle(axis, radians)
    logged = qn.log(q)
    if radians < math.pi - 1e-9:  # at a half turn either axis direction is right
        np.testing.assert_allclose(logged, 0.5 * radians * axis, atol=1e-9)
    assert qn.angle(q) == pytest.approx(radians, abs=1e-9)


@given(unit_quaternions(), scales)
def test_log_ignores_sign_and_scale(q, scale):
    if abs(q[0]) > 1e-9:
        np.testing.assert_allclose(qn.log(-q), qn.log(q), atol=1e-12)
        np.testing.assert_allclose(qn.log(scale * q), qn.log(q), atol=1e-12)
    else:  # a half turn: +axis and -axis are the same rotation, either log is right (scaling
        # can flush a subnormal w to -0 and so pick the other one)
        np.testing.assert_allclose(np.abs(qn.log(-q)), np.abs(qn.log(q)), atol=1e-12)
        np.testing.assert_allclose(np.abs(qn.log(scale * q)), np.abs(qn.log(q)), atol=1e-12)
    assert 0.0 <= qn.angle(q) <= math.pi + 1e-12


def test_log_of_tiny_rotation_has_no_division_blow_up():
    q = np.array([1.0, 1e-14, 0.0, 0.0])
    np.testing.assert_allclose(qn.log(q), [1e-14, 0, 0], rtol=1e-6)
    assert np.all(np.isfinite(qn.log(np.array([1.0, 1e-300, 0, 0]))))


def test_log_stack():
    qs = np.stack([qn.IDENTITY, qn.from_axis_angle([0, 1, 0], 1.0), -qn.from_axis_angle([0, 1, 0], 1.0)])
    np.testing.assert_allclose(qn.log(qs), [[0, 0, 0], [0, 0.5, 0], [0, 0.5, 0]], atol=1e-15)


# --- pose difference --------------------------------------------------------------------------


@given(unit_quaternions(), unit_quaternions())
def test_pose_distance_symmetric_and_non_negative(a, b):
    d = qn.pose_distance(a, b)
    assert d >= 0.0
    assert d == pytest.approx(qn.pose_distance(b, a), abs=1e-12)
    assert d <= (math.pi / 2) ** 2 + 1e-9


@given(unit_quaternions(), unit_quaternions(), scales, scales)
def test_pose_distance_invariant_to_sign_and_scale(a, b, sa, sb):
    d = qn.pose_distance(a, b)
    assert qn.pose_distance(-a, b) == pytest.approx(d, abs=1e-12)
    assert qn.pose_distance(a, -b) == pytest.approx(d, abs=1e-12)
    assert qn.pose_distance(sa * a, sb * b) == pytest.approx(d, abs=1e-12)
    assert qn.pose_distance(-sa * a, -sb * b) == pytest.approx(d, abs=1e-12)


@given(unit_quaternions(), unit_quaternions())
def test_pose_distance_is_squared_half_angle_between(a, b):
    relative = qn.to_matrix(a).T @ qn.to_matrix(b)
    between = math.acos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0))
    assert qn.pose_distance(a, b) == pytest.approx((between / 2.0) ** 2, abs=1e-6)


@given(unit_quaternions(), st.floats(min_value=1e-3, max_value=math.pi), unit_quaternions())
def test_pose_distance_zero_iff_same_rotation(q, radians, axis_source):
    assert qn.pose_distance(q, q) == pytest.approx(0.0, abs=1e-20)
    assert qn.pose_distance(q, -q) == pytest.approx(0.0, abs=1e-20)
    axis = axis_source[1:] if np.linalg.norm(axis_source[1:]) > 1e-3 else np.array([1.0, 0.0, 0.0])
    other = qn.multiply(q, qn.from_axis_angle(axis, radians))
    assert qn.pose_distance(q, other) == pytest.approx((radians / 2) ** 2, rel=1e-6, abs=1e-12)
    assert qn.pose_distance(q, other) > 0.0


def test_pose_distance_exact_values():
    turn = qn.from_axis_angle([0, 0, 1], 0.4)
    assert qn.pose_distance(qn.IDENTITY, turn) == pytest.approx(0.04)
    assert qn.pose_distance(turn, turn) == 0.0
    # a half turn is the farthest apart two rotations can be: (pi / 2)^2
    assert qn.pose_distance(qn.IDENTITY, [0, 1, 0, 0]) == pytest.approx((math.pi / 2) ** 2)
    # an F-curve-interpolated (shortened) identity is still the identity
    assert qn.pose_distance([0.5, 0, 0, 0], qn.IDENTITY) == 0.0


def test_pose_distance_against_a_stack():
    examples = np.stack([qn.from_axis_angle([1, 0, 0], a) for a in (0.0, 0.2, -0.6)])
    d = qn.pose_distance(qn.IDENTITY, examples)
    assert d.shape == (3,)
    np.testing.assert_allclose(d, [0.0, 0.01, 0.09], atol=1e-15)


# --- as_unit ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    [
        [0.0, 0.0, 0.0, 0.0],
        [1e-13, 0.0, 0.0, 0.0],
        [float("nan"), 0.0, 0.0, 0.0],
        [1.0, float("inf"), 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [[1.0, 0.0], [0.0, 1.0]],
        [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]],
    ],
)
def test_as_unit_rejects_what_is_no_rotation(bad):
    with pytest.raises(QuaternionError):
        qn.as_unit(bad)


def test_as_unit_error_is_a_value_error():
    assert issubclass(QuaternionError, ValueError)


@given(unit_quaternions(), scales)
def test_as_unit_normalises(q, scale):
    np.testing.assert_allclose(qn.as_unit(scale * q), q, atol=1e-12)


def test_as_unit_stack():
    np.testing.assert_allclose(qn.as_unit([[2.0, 0, 0, 0], [0, 0, 3.0, 4.0]]), [[1, 0, 0, 0], [0, 0, 0.6, 0.8]])


# --- mirroring ------------------------------------------------------------------------------

REFLECT = np.diag([-1.0, 1.0, 1.0])


@given(unit_quaternions())
def test_mirror_with_identity_rests_negates_y_and_z(q):
    mirrored = qn.mirror_local_rotation(q, np.eye(3), np.eye(3))
    assert same_rotation(mirrored, q * np.array([1.0, 1.0, -1.0, -1.0]))


def test_mirror_exact_example():
    q = qn.as_unit([0.9, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(qn.mirror_local_rotation(q, np.eye(3), np.eye(3)), q * [1, 1, -1, -1], atol=1e-12)


@given(unit_quaternions(), unit_quaternions())
def test_mirror_with_mirrored_rest_frames(q, rest):
    # A left bone's rest orientation and its right partner's, mirrored like Blender's X-mirror edit.
    source = qn.to_matrix(rest)
    mirror = REFLECT @ source @ REFLECT
    assert np.linalg.det(mirror) == pytest.approx(1.0)
    once = qn.mirror_local_rotation(q, source, mirror)
    assert same_rotation(once, q * np.array([1.0, 1.0, -1.0, -1.0]))
    twice = qn.mirror_local_rotation(once, mirror, source)
    assert same_rotation(twice, q)


@given(unit_quaternions(), unit_quaternions(), unit_quaternions())
def test_mirror_is_an_involution_for_any_rests(q, rest_a, rest_b):
    a, b = qn.to_matrix(rest_a), qn.to_matrix(rest_b)
    back = qn.mirror_local_rotation(qn.mirror_local_rotation(q, a, b), b, a)
    assert same_rotation(back, q)


@given(unit_quaternions(), unit_quaternions())
def test_mirror_matches_reflected_armature_rotation(q, rest):
    source = qn.to_matrix(rest)
    mirror = REFLECT @ source @ REFLECT
    mirrored = qn.mirror_local_rotation(q, source, mirror)
    in_armature = source @ qn.to_matrix(q) @ source.T
    np.testing.assert_allclose(mirror @ qn.to_matrix(mirrored) @ mirror.T, REFLECT @ in_armature @ REFLECT, atol=1e-9)
