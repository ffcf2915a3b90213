"""Distances along a mesh's edges and the rim of a part of it (kimono_addon.core.mesh_graph)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import mesh_graph


def _grid(n, spacing=1.0):
    """An n x n grid of vertices joined to their right and upper neighbours."""
    xy = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2) * spacing
    positions = np.column_stack([xy, np.zeros(len(xy))])
    index = np.arange(n * n).reshape(n, n)
    edges = np.concatenate([np.column_stack([index[:-1].ravel(), index[1:].ravel()]),
                            np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])])
    return positions, edges


def test_distances_along_a_grid_are_manhattan_from_the_nearest_source():
    positions, edges = _grid(7, spacing=0.5)
    sources = np.zeros(len(positions), dtype=bool)
    sources[[0, 48]] = True  # two corners
    distance = mesh_graph.edge_distances(positions, edges, sources, limit=100.0)
    manhattan = np.minimum(np.abs(positions - positions[0]).sum(1), np.abs(positions - positions[48]).sum(1))
    np.testing.assert_allclose(distance, manhattan)


def test_beyond_the_limit_is_infinite_and_a_detached_piece_is_never_reached():
    positions, edges = _grid(5)
    positions = np.vstack([positions, [[0.0, 0.0, 0.1]]])  # a vertex 0.1 above the source, on no edge
    sources = np.zeros(len(positions), dtype=bool)
    sources[0] = True
    distance = mesh_graph.edge_distances(positions, edges, sources, limit=2.0)
    assert np.isinf(distance[-1])  # near through the air, not along the surface
    reached = np.isfinite(distance)
    assert np.all(distance[reached] <= 2.0)
    assert reached.sum() == 6  # (0,0), two at 1, three at 2


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 9), st.floats(0.0, 12.0), st.integers(0, 10 ** 6))
def test_the_distance_is_the_shortest_path(n, limit, seed):
    positions, edges = _grid(n)
    rng = np.random.default_rng(seed)
    positions[:, :2] += rng.uniform(-0.3, 0.3, size=(len(positions), 2))
    sources = rng.random(len(positions)) < 0.2
    distance = mesh_graph.edge_distances(positions, edges, sources, limit)
    # A plain Dijkstra, one vertex at a time: the reference.
    length = np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)
    best = np.where(sources, 0.0, np.inf)
    done = np.zeros(len(positions), dtype=bool)
    while True:
        open_ = np.where(done, np.inf, best)
        v = int(np.argmin(open_))
        if not np.isfinite(open_[v]):
            break
        done[v] = True
        for (a, b), d in zip(edges, length):
            if a == v or b == v:
                other = b if a == v else a
                best[other] = min(best[other], best[v] + d)
    best[best > limit] = np.inf
    np.testing.assert_allclose(distance, best)


@pytest.mark.parametrize("rings, expected", [(1, [3]), (2, [2, 3]), (5, [0, 1, 2, 3])])
def test_the_rim_is_the_rings_of_a_part_next_to_the_rest(rings, expected):
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]])  # a path 0-1-2-3-4-5
    inside = np.array([True, True, True, True, False, False])
    assert np.flatnonzero(mesh_graph.rim(edges, inside, rings)).tolist() == expected
