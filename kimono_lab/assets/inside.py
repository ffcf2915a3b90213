"""The winding number of a closed triangle mesh at many points at once, exactly, by counting the
signed crossings of one ray per point. Pure numpy.

``kimono_lab.winding`` sums every triangle's solid angle at every point: exact, but
``O(points x triangles)``, a second a pose for a body's arm. For a closed, consistently
oriented mesh the winding number at a point off the surface is also the number of times a ray
from it leaves the mesh less the times it enters. Here every ray runs along one direction, so
the triangles are bucketed once by where they fall across it (a grid in the plane at right
angles to it), and each point is tested against the triangles of its own cell only.

Exact for points off the surface: a ray through an edge or a vertex is decided as for the point
moved by an infinitesimal step in the plane (simulation of simplicity), and each edge's side
test is computed the same way in both triangles that share it, so a crossing through an edge is
counted once.
"""
import numpy as np

CELL = 0.01  # metres: the grid's cells across the rays (about a body quad)
SKEW = (0.0123, 0.0234, 0.0345)  # added to the rays' direction: off the axes, so not along a mesh's aligned edges


def _frame(direction):
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    u = np.cross(d, (1.0, 0.0, 0.0) if abs(d[0]) < 0.9 else (0.0, 1.0, 0.0))
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(d, u), d])


def _side(a, b, p):
    """The sign of the 2D cross product (b - a) x (p - a) (N, 2 arrays), for ``p`` moved by an
    infinitesimal step (1, e) with 0 < e << 1: exactly negated when ``a`` and ``b`` trade places,
    since the caller passes every edge from its lower vertex to its higher."""
    value = (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])
    # Moved along (1, e): d/dp of the cross product is (-(b - a)_y, (b - a)_x).
    first = -(b[:, 1] - a[:, 1])
    second = b[:, 0] - a[:, 0]
    sign = np.sign(value)
    sign = np.where(sign == 0, np.sign(first), sign)
    return np.where(sign == 0, np.sign(second), sign)


def across(points):
    """A direction for the rays from ``points``: the one their cloud is thinnest along (an arm's
    points, a tube, are crossed rather than run along, through few of its triangles), skewed."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 3:
        return np.array(SKEW) + (0.0, 0.0, 1.0)
    _, vectors = np.linalg.eigh(np.cov(points.T))
    thinnest = vectors[:, 0] * (1.0 if vectors[np.argmax(np.abs(vectors[:, 0])), 0] > 0 else -1.0)
    return thinnest + SKEW


def winding_numbers(points, vertices, triangles, direction=None, cell=CELL):
    """The winding number of the closed mesh ``vertices (V, 3)``, ``triangles (T, 3)`` (outward
    normals by the right-hand rule) at each of ``points (N, 3)``: an integer per point, 1 inside
    a part of the mesh, 2 inside two overlapping parts, 0 outside. Points on the surface get
    either side's number. The rays run along ``direction`` (any; by default ``across`` the
    points: the same numbers, found faster)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    out = np.zeros(len(points), dtype=np.int64)
    if len(points) == 0 or len(triangles) == 0:
        return out
    frame = _frame(across(points) if direction is None else direction)
    flat, along = vertices @ frame[:2].T, vertices @ frame[2]
    where, height = points @ frame[:2].T, points @ frame[2]
    # The triangles' cells: every cell their box across the rays touches.
    corners = flat[triangles]  # (T, 3, 2)
    low = np.floor(corners.min(axis=1) / cell).astype(np.int64)
    high = np.floor(corners.max(axis=1) / cell).astype(np.int64)
    origin = np.minimum(low.min(axis=0), np.floor(where.min(axis=0) / cell).astype(np.int64))
    low, high = low - origin, high - origin
    width = int(max(high[:, 1].max(), np.floor(where[:, 1].max() / cell) - origin[1])) + 1
    spans = high - low + 1
    counts = spans[:, 0] * spans[:, 1]
    owner = np.repeat(np.arange(len(triangles)), counts)
    step = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    rows = low[owner, 0] + step // spans[owner, 1]
    columns = low[owner, 1] + step % spans[owner, 1]
    codes = rows * width + columns
    order = np.argsort(codes, kind="stable")
    codes, owner = codes[order], owner[order]
    mine = np.floor(where / cell).astype(np.int64) - origin
    code = mine[:, 0] * width + mine[:, 1]
    begin, end = np.searchsorted(codes, code, "left"), np.searchsorted(codes, code, "right")
    # Every (point, triangle of its cell) pair.
    many = end - begin
    point = np.repeat(np.arange(len(points)), many)
    triangle = owner[np.repeat(begin, many) + np.arange(many.sum()) - np.repeat(np.cumsum(many) - many, many)]
    p = where[point]
    corner = triangles[triangle]
    sides = []
    for k in range(3):
        i, j = corner[:, k], corner[:, (k + 1) % 3]
        forward = i < j
        lo, hi = np.where(forward, i, j), np.where(forward, j, i)
        sides.append(_side(flat[lo], flat[hi], p) * np.where(forward, 1, -1))
    sides = np.stack(sides, axis=1)
    covered = np.all(sides > 0, axis=1) | np.all(sides < 0, axis=1)
    # Where the ray meets the triangle: its height along the rays there, by barycentrics.
    a, b, c = (flat[corner[:, k]] for k in range(3))
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        wb = ((p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (p[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / area
        wc = ((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])) / area
        meet = (1 - wb - wc) * along[corner[:, 0]] + wb * along[corner[:, 1]] + wc * along[corner[:, 2]]
    ahead = covered & (meet > height[point])
    # A triangle counter-clockwise across the rays faces along them: the ray leaves through it.
    np.add.at(out, point[ahead], np.where(sides[ahead, 0] > 0, 1, -1))
    return out
