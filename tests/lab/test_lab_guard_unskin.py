"""The rest-body inside test (what-if): the blend's fixed point, and the weights on a triangle."""
import numpy as np

from kimono_lab import guard_unskin as gu

# Two boxes at rest, one per bone, 10 cm apart along x: bone 0's for x < -0.05, bone 1's for x > 0.05.
BOXES = np.array([[[-1.0, -0.1, -0.1], [-0.05, 0.1, 0.1]], [[0.05, -0.1, -0.1], [1.0, 0.1, 0.1]]])


def _nearest(points):
    """Each point's nearest point on the two boxes' surfaces, the face's normal, the box."""
    best = np.full(len(points), np.inf)
    near, normal, face = np.zeros_like(points), np.zeros_like(points), np.zeros(len(points), dtype=int)
    for box, (low, high) in enumerate(BOXES):
        clamped = np.clip(points, low, high)
        inside = np.all((points > low) & (points < high), axis=1)
        # Inside a box, the nearest face is the nearest of its six planes.
        gaps = np.concatenate([points - low, high - points], axis=1)
        side = gaps.argmin(axis=1)
        on_face = points.copy()
        axis = side % 3
        rows = np.arange(len(points))
        on_face[rows, axis] = np.where(side < 3, low[axis], high[axis])
        surface = np.where(inside[:, None], on_face, clamped)
        outward = np.zeros_like(points)
        outward[rows, axis] = np.where(side < 3, -1.0, 1.0)
        away = points - clamped
        length = np.linalg.norm(away, axis=1, keepdims=True)
        normal_here = np.where(inside[:, None], outward, away / np.maximum(length, 1e-12))
        distance = np.linalg.norm(points - surface, axis=1)
        closer = distance < best
        best[closer], near[closer], normal[closer], face[closer] = distance[closer], surface[closer], normal_here[closer], box
    return near, normal, face


def _weights_at(face, _points):
    return np.eye(2)[face]


def _bent_elbow():
    """Bone 1 turned 90 degrees about z at the origin: its box now points along +y."""
    turn = np.eye(4)
    turn[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    return np.array([np.eye(4), turn])


def test_a_vertex_inside_the_other_part_is_found_from_its_own_weights():
    deform = _bent_elbow()
    points = np.array([[0.03, 0.5, 0.0],    # inside bone 1's box as posed
                       [0.5, 0.5, 0.0],     # outside both as posed
                       [-0.5, 0.0, 0.0]])   # inside bone 0's box
    own = np.array([[1.0, 0.0]] * 3)  # skinned to bone 0, as a sleeve hanging onto the hip is to the arm
    side, _, converged = gu.fixed_point(points, own, deform, _nearest, _weights_at)
    assert converged.all()
    assert side[0] < -0.02 and side[1] > 0.3 and side[2] < -0.05
    # Taken back with bone 0 alone and not iterated, the first vertex is outside every box at
    # rest: one step without the fixed point misses it.
    side, _, converged = gu.fixed_point(points, own, deform, _nearest, _weights_at, iterations=0)
    assert side[0] > 0.3 and not converged.any()


def test_inside_is_the_union_of_the_starts():
    deform = _bent_elbow()
    points = np.array([[0.03, 0.5, 0.0], [0.5, 0.5, 0.0], [0.0, 0.08, 0.0]])
    found, hits, unsettled = gu.inside(points, gu.bone_starts(len(points), 2, [0, 1]), deform, _nearest, _weights_at)
    assert found.tolist() == [True, False, True]
    assert len(hits) == 2 and all(h.shape == (3,) for h in hits)
    assert not unsettled.any()


def test_the_weights_on_a_triangle_are_its_corners_interpolated():
    vertices = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 1, 0]])
    triangles = np.array([[0, 1, 2]])
    weights = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    points = np.array([[0.0, 0, 0], [1.0, 0, 0], [1 / 3, 1 / 3, 0], [0.5, 0.5, 0]])
    got = gu.barycentric_weights(vertices, triangles, weights, np.zeros(4, dtype=int), points)
    assert np.allclose(got, [[1, 0, 0], [0, 1, 0], [1 / 3, 1 / 3, 1 / 3], [0, 0.5, 0.5]])


def _swinging(depth_by_face):
    """A rest body on which a vertex swings between two parts: right of x = 0 the nearest
    face is bone 1's, left of it bone 0's; ``depth_by_face`` how far behind each face it is."""
    def nearest(points):
        face = (points[:, 0] >= 0).astype(int)
        near = points + np.array([0.0, 0.0, 1.0]) * np.asarray(depth_by_face)[face][:, None]
        return near, np.tile([0.0, 0.0, 1.0], (len(points), 1)), face
    return nearest


def test_a_vertex_swinging_between_two_parts_is_inside_only_when_inside_both():
    shift = np.eye(4)
    shift[0, 3] = 1.0  # bone 1 moves its skin 1 m along x: taken back by it, x = 0.5 goes to -0.5
    deform = np.array([np.eye(4), shift])
    point, start = np.array([[0.5, 0.0, 0.0]]), np.array([[1.0, 0.0]])
    side, before, converged = gu.fixed_point(point, start, deform, _swinging([0.01, 0.01]), _weights_at, damping=1.0)
    assert not converged.any() and side[0] < 0 and before[0] < 0
    found, _, unsettled = gu.inside(point, [start], deform, _swinging([0.01, 0.01]), _weights_at, damping=1.0)
    assert found.all() and unsettled.all()
    found, _, _ = gu.inside(point, [start], deform, _swinging([0.01, -0.01]), _weights_at, damping=1.0)
    assert not found.any()
