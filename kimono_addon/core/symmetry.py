"""Left-right vertex correspondence of a symmetric mesh (mirror plane X = 0)."""
import itertools

import numpy as np


def mirror_correspondence(positions, tolerance):
    """For every vertex, the index of the vertex nearest its mirror image ``(-x, y, z)``.

    Returns ``(indices, distances)``; a distance above ``tolerance`` marks a vertex without a
    symmetric partner (its index is then -1). Works on a hash grid of cell ``tolerance``, so the
    cost is linear in the vertex count.
    """
    positions = np.asarray(positions, dtype=float)
    mirrored = positions * np.array([-1.0, 1.0, 1.0])
    all_keys = _cell_keys(np.floor(positions / tolerance).astype(np.int64))
    order = np.argsort(all_keys, kind="stable")
    keys = all_keys[order]
    best = np.full(len(positions), -1, dtype=np.int64)
    best_distance = np.full(len(positions), np.inf)
    query_cells = np.floor(mirrored / tolerance).astype(np.int64)
    for offset in itertools.product((-1, 0, 1), repeat=3):
        query_keys = _cell_keys(query_cells + np.array(offset))
        start = np.searchsorted(keys, query_keys, side="left")
        stop = np.searchsorted(keys, query_keys, side="right")
        for step in range(int((stop - start).max(initial=0))):
            has = start + step < stop
            candidate = order[np.minimum(start + step, len(order) - 1)]
            distance = np.where(has, np.linalg.norm(positions[candidate] - mirrored, axis=1), np.inf)
            better = distance < best_distance
            best[better] = candidate[better]
            best_distance[better] = distance[better]
    best[best_distance > tolerance] = -1
    return best, best_distance


def _cell_keys(cells):
    # Integer cells -> one sortable int64 key (21 bits per axis, offset to be non-negative).
    shifted = cells + (1 << 20)
    return (shifted[:, 0] << 42) | (shifted[:, 1] << 21) | shifted[:, 2]
