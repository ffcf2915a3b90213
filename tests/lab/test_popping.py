"""The popping rate's math: steps per degree turned, the turn between frames, the floor."""
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kimono_lab import popping


def _about_x(degrees):
    half = np.radians(np.asarray(degrees, dtype=float)) / 2
    return np.stack([np.cos(half), np.sin(half), 0 * half, 0 * half], axis=-1)


def test_the_turn_is_the_largest_joint_angle_between_frames():
    first = _about_x([0, 10, 13])
    second = _about_x([0, 0, 0])
    turns = popping.turn_degrees(np.stack([first, second], axis=1))
    assert turns == pytest.approx([10, 3])


def test_a_quaternion_and_its_negation_are_no_turn():
    q = _about_x([30, 30])
    q[1] *= -1
    assert popping.turn_degrees(q[:, None, :]) == pytest.approx([0.0], abs=1e-6)


def test_still_frames_divide_by_the_floor():
    assert popping.rates([10.0, 10.0], [0.0, 5.0]) == pytest.approx([20.0, 2.0])


def test_summary_counts_frames_over_the_goal():
    result = popping.summary([1, 2, 3, 4], [5.0, 30.0, 1.0], [1.0, 1.0, 0.1])
    assert result["over_goal"] == 1 and result["worst_frame"] == 3 and result["worst_mm_per_deg"] == 30.0


@given(st.lists(st.floats(0, 1e3), min_size=1, max_size=30), st.floats(0, 180))
def test_rates_never_exceed_the_step_over_the_floor(steps, turn):
    rates = popping.rates(steps, [turn] * len(steps))
    assert np.all(rates <= np.asarray(steps) / popping.FLOOR_DEG + 1e-9)
