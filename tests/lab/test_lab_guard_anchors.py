"""The what-if guard bound to the skin: anchors picked from the poses tried, and the plane test."""
import numpy as np
import pytest

from kimono_lab import guard_anchors as ga


def test_anchors_take_the_nearest_first_then_other_places():
    rest = np.array([[0.0, 0, 0], [0.01, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    # One garment vertex, four poses: near body vertex 1 (5 mm), its neighbour 0 (3 mm, nearest),
    # vertex 2 (4 cm) and vertex 3 (2 cm).
    indices = np.array([[1], [0], [2], [3]])
    distances = np.array([[0.005], [0.003], [0.04], [0.02]])
    anchors = ga.pick_anchors(indices, distances, rest, count=3, spacing=0.02)
    # 0 first; 1 is within 2 cm of it at rest (a neighbour), so the slots go to 3, then 2.
    assert anchors.tolist() == [[0, 3, 2]]
    assert ga.pick_anchors(indices, distances, rest, count=2, spacing=0.02).tolist() == [[0, 3]]


def test_anchors_pad_with_none_and_skip_poses_with_nothing_near():
    rest = np.zeros((3, 3))
    indices = np.array([[ga.NONE, 2], [ga.NONE, 2]])
    distances = np.array([[np.inf, 0.01], [np.inf, 0.02]])
    anchors = ga.pick_anchors(indices, distances, rest, count=2)
    assert anchors.tolist() == [[ga.NONE, ga.NONE], [2, ga.NONE]]  # the same vertex twice is one anchor
    assert anchors.dtype == np.int32
    assert ga.pick_anchors(np.zeros((0, 4), int), np.zeros((0, 4)), rest).shape == (4, 4)


def _sphere(count=2000, radius=0.1):
    """Points on a sphere (Fibonacci) and their outward normals."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    phi = np.pi * (1 + 5 ** 0.5) * k
    normals = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], axis=1)
    return radius * normals, normals


def test_push_out_moves_points_inside_out_along_the_nearest_anchors_normal():
    skin, normals = _sphere()
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    radii = rng.uniform(0.07, 0.13, size=300)
    points = directions * radii[:, None]
    # Each point's anchors: its nearest skin vertex and three random ones.
    nearest = np.argmin(np.linalg.norm(points[:, None] - skin[None], axis=2), axis=1)
    anchors = np.column_stack([rng.integers(0, len(skin), size=(300, 3)), nearest])
    out = ga.push_out(points, anchors, skin, normals, offset=0.003)
    r = np.linalg.norm(out, axis=1)
    inside = radii < 0.1 + 0.003
    # Moved: out to the offset in front of the nearest skin vertex's plane; on a 2,000-vertex
    # sphere of 10 cm that is at least 2 mm outside the sphere itself.
    assert np.all(r[inside] > 0.102)
    height = np.einsum("ij,ij->i", out - skin[nearest], normals[nearest])
    assert height[inside] == pytest.approx(0.003, abs=1e-12)
    assert np.array_equal(out[~inside], points[~inside])  # far enough out already: not moved


def test_push_out_leaves_points_without_anchors_or_out_of_reach():
    skin, normals = _sphere(200)
    points = np.array([[0.0, 0.0, 0.05], [0.0, 0.0, 0.05]])
    anchors = np.array([[ga.NONE] * 2, [int(np.argmax(skin[:, 2]))] * 2])
    assert np.array_equal(ga.push_out(points, anchors, skin, normals, 0.003, reach=0.01), points)
    assert ga.push_out(points, anchors, skin, normals, 0.003)[1, 2] > 0.1  # within reach: moved
