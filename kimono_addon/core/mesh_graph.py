"""Distances over a mesh's edges (no bpy): how far each vertex is from a set of vertices,
walking the surface rather than through the air. A sleeve's bag hangs a few centimetres from
the side it is not sewn to; measured through the air the two would count as near."""
import numpy as np


def edge_distances(positions, edges, sources, limit):
    """Per vertex, the length of the shortest path along ``edges`` ((E, 2) vertex indices) from
    any vertex in ``sources`` (bool mask, distance 0), where that is at most ``limit``; ``inf``
    beyond it. Relaxed over all edges at once until nothing shortens (each round reaches at least
    one edge further; the rounds are bounded by the vertex count)."""
    positions = np.asarray(positions, dtype=float)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    distance = np.where(np.asarray(sources, dtype=bool), 0.0, np.inf)
    if edges.size == 0:
        return distance
    a, b = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(positions[a] - positions[b], axis=1)
    for _ in range(len(distance)):
        updated = distance.copy()
        np.minimum.at(updated, b, distance[a] + length)
        np.minimum.at(updated, a, distance[b] + length)
        updated[updated > limit] = np.inf
        if np.array_equal(updated, distance):
            break
        distance = updated
    return distance


def rim(edges, inside, rings=1):
    """The vertices of ``inside`` (bool mask) within ``rings`` edges of one outside it."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    inside = np.asarray(inside, dtype=bool)
    near = ~inside
    for _ in range(rings):
        grown = near.copy()
        grown[edges[:, 0][near[edges[:, 1]]]] = True
        grown[edges[:, 1][near[edges[:, 0]]]] = True
        near = grown
    return inside & near
