"""The body cut into parts by its skinning weights, for the fast body guard: which skin each part
holds, and which parts a garment covers. Pure numpy.

A part is the skin one bone carries: the vertices it weighs at least ``OWN``, and those it weighs
most. Parts overlap where the skin is shared. A bone that shares more than ``shared`` of its skin
with its parent joins its parent's part: the torso's chain, the shoulders, the neck and the hands
of a MakeHuman body, whose skin no one bone carries. A part with fewer than ``MIN_POINTS``
vertices is dropped (its skin is in its neighbours' parts).
"""
import itertools

import numpy as np

OWN = 0.35  # a bone owns the skin it weighs at least this much, and the skin it weighs most
PARENT_SHARE = 0.2  # skin its parent weighs at least this much is shared with the parent
MIN_POINTS = 20
SHARED = 0.19  # the guard's default: a bone sharing more of its skin than this is in its parent's part
REACH, SHARE = 0.05, 0.2  # a part is covered when this share of its skin is within REACH metres of the garment
PAIRS = 1 << 20  # point pairs compared at once by near_any (about 50 MB of work arrays)


def part_points(weights, names, parents, shared=SHARED):
    """The parts: [(bone name, indices of its vertices)] from ``weights`` (vertices x groups,
    the columns named ``names``), for the deforming bones ``parents`` (bone name -> its parent's
    name or None). Groups that are no deforming bone's are left out; with ``shared`` None no
    part is merged into its parent's."""
    weights = np.asarray(weights, dtype=float)
    if weights.size == 0:
        return []
    largest = weights.argmax(axis=1)
    owned = {name: (weights[:, column] >= OWN) | ((largest == column) & (weights[:, column] > 0))
             for column, name in enumerate(names) if name in parents}
    column_of = {name: column for column, name in enumerate(names)}

    def root(name):
        seen = set()
        while shared is not None and parents.get(name) in owned and name not in seen:
            seen.add(name)  # a malformed hierarchy must not loop
            mine = owned[name]
            if (mine & (weights[:, column_of[parents[name]]] >= PARENT_SHARE)).sum() <= shared * max(mine.sum(), 1):
                break
            name = parents[name]
        return name

    merged = {}
    for name, mask in owned.items():
        top = root(name)
        merged[top] = merged.get(top, np.zeros(len(weights), dtype=bool)) | mask
    return [(name, np.flatnonzero(mask)) for name, mask in merged.items() if mask.sum() >= MIN_POINTS]


def near_any(points, others, reach, chunk=4096):
    """Whether each of ``points`` (N, 3) is within ``reach`` of one of ``others`` (M, 3).
    ``others`` are sorted into cells ``reach`` wide, so a point is compared only with those in
    the 27 cells around its own; ``near_any_reference`` is the plain form."""
    points, others = np.asarray(points, dtype=float).reshape(-1, 3), np.asarray(others, dtype=float).reshape(-1, 3)
    near = np.zeros(len(points), dtype=bool)
    if len(points) == 0 or len(others) == 0:
        return near
    if not reach > 0:
        raise ValueError("reach must be above 0")
    cells = np.floor(others / reach).astype(np.int64)
    low = cells.min(axis=0) - 1
    size = cells.max(axis=0) - low + 2

    def code(c):
        c = c - low
        return (c[:, 0] * size[1] + c[:, 1]) * size[2] + c[:, 2]

    codes = code(cells)
    order = np.argsort(codes, kind="stable")
    codes, others = codes[order], others[order]
    for begin in range(0, len(points), chunk):
        block = points[begin:begin + chunk]
        own = np.floor(block / reach).astype(np.int64)
        found = np.zeros(len(block), dtype=bool)
        for offset in itertools.product((-1, 0, 1), repeat=3):
            cell = own + offset
            ok = np.all((cell >= low) & (cell < low + size), axis=1) & ~found
            rows = np.flatnonzero(ok)
            keys = code(cell[rows])
            start, end = np.searchsorted(codes, keys, "left"), np.searchsorted(codes, keys, "right")
            # In pieces of at most PAIRS point pairs, so that dense cells cannot exhaust memory.
            total = np.cumsum(end - start)
            piece_start = 0
            while piece_start < len(rows):
                below = total[piece_start - 1] if piece_start else 0
                piece_end = max(piece_start + 1, int(np.searchsorted(total, below + PAIRS, "right")))
                piece = slice(piece_start, piece_end)
                counts = end[piece] - start[piece]
                piece_start = piece_end
                if counts.sum() == 0:
                    continue
                pair_rows = np.repeat(rows[piece], counts)
                first = np.repeat(start[piece] - np.cumsum(counts) + counts, counts)
                pair_cols = np.arange(counts.sum()) + first
                close = np.einsum("ij,ij->i", *(2 * [block[pair_rows] - others[pair_cols]])) <= reach * reach
                found[pair_rows[close]] = True
        near[begin:begin + chunk] = found
    return near


def near_any_reference(points, others, reach):
    """``near_any`` as every pair compared: the readable form the tests hold it to."""
    points, others = np.asarray(points, dtype=float).reshape(-1, 3), np.asarray(others, dtype=float).reshape(-1, 3)
    if len(others) == 0:
        return np.zeros(len(points), dtype=bool)
    distances = np.linalg.norm(points[:, None, :] - others[None, :, :], axis=2)
    return distances.min(axis=1) <= reach


def covered(parts, skin, garment, reach=REACH, share=SHARE):
    """The ``parts`` (``part_points``) the garment covers: at least ``share`` of their skin
    (``skin``, the body's vertices) within ``reach`` of a garment vertex (``garment``, in the
    body's space), both at rest. A kimono leaves the head, the feet and the fingers out."""
    near = near_any(skin, garment, reach)
    return [(name, indices) for name, indices in parts if near[indices].sum() >= share * len(indices)]
