"""What-if: which garment vertices are inside the posed body, found in the body's rest pose.

The body is skinned: each point of its skin is its rest point moved by the blend of its bones'
matrices. A garment vertex ``x`` inside the posed body is inside some part of it, and taken back
by that part's blend (``skinning.unskin``) it lands inside the body at rest, where nothing moves
from frame to frame: a signed distance field there could be made once, and each frame would be
lookups, no search over the posed body.

Which blend is not known beforehand: it is the blend of the skin nearest the vertex, where the
vertex is. So it is found by a fixed point: start from a blend (one bone's matrix, or the
garment vertex's own weights), take the vertex back with it, find the nearest point of the rest
body, read the body's weights there, move the weights part of the way to those (``DAMPING``) and
take the vertex back again; stop where the weights stay. The vertex is inside where the fixed
point is behind the rest body's nearest face, or where it has not settled but its last two steps
were both behind it (swinging between two parts, inside each).
Where the body meets itself (an arm pressed into the side) a vertex is inside two parts at once,
and each start finds one: the vertex is inside if any start says so.

Pure numpy; the nearest point of the rest body is a callable, a BVH in the measurement
(``guard_unskin_check``), a distance field in a guard that would ship.
"""
import numpy as np

from kimono_addon.core import skinning

ITERATIONS = 10
# Each step goes this part of the way to the weights read at the nearest point. All the way, a
# vertex between two parts can swing from one to the other and never settle.
DAMPING = 0.5
CONVERGED = 0.002  # metres: a further step moves the vertex in the rest pose less than this
INSIDE = 0.001  # metres behind the rest body's nearest face before a vertex counts as inside


def barycentric_weights(vertices, triangles, vertex_weights, triangle_index, points):
    """Per point, the body's weights at it: its triangle's corners' weights ``(V, B)``
    interpolated at the point's barycentric coordinates (the point on the triangle)."""
    corners = triangles[triangle_index]
    a, b, c = (vertices[corners[:, i]] for i in range(3))
    v0, v1, v2 = b - a, c - a, points - a
    d00, d01, d11 = (np.einsum("ij,ij->i", p, q) for p, q in ((v0, v0), (v0, v1), (v1, v1)))
    d20, d21 = np.einsum("ij,ij->i", v2, v0), np.einsum("ij,ij->i", v2, v1)
    den = d00 * d11 - d01 * d01
    den = np.where(np.abs(den) > 1e-18, den, 1.0)  # a degenerate triangle: its first corner
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    u = 1.0 - v - w
    return (u[:, None] * vertex_weights[corners[:, 0]] + v[:, None] * vertex_weights[corners[:, 1]]
            + w[:, None] * vertex_weights[corners[:, 2]])


def fixed_point(points, start_weights, deform, nearest, weights_at, iterations=ITERATIONS, damping=DAMPING):
    """The blend fixed point of each posed point from ``start_weights (N, B)``.

    ``deform (B, 4, 4)``: each bone's rest-to-posed matrix (``skinning.deform_matrices``);
    ``nearest(rest_points)``: the rest body's nearest points, their face normals and face indices;
    ``weights_at(face_index, nearest_points)``: the body's weights there. Each step moves the
    weights ``damping`` of the way to those read (1: all the way).
    Returns the signed distance behind the rest body's nearest face (negative inside) at the
    last step and at the one before, and whether the fixed point was reached."""
    weights = np.asarray(start_weights, dtype=float)
    rest = skinning.unskin(points, skinning.blend_matrices(weights, deform))
    step = np.full(len(rest), np.inf)
    side = np.full(len(rest), np.inf)
    for _ in range(iterations):
        near, normal, face = nearest(rest)
        side = np.einsum("ij,ij->i", rest - near, normal)
        weights = weights + damping * (weights_at(face, near) - weights)
        moved = skinning.unskin(points, skinning.blend_matrices(weights, deform))
        step = np.linalg.norm(moved - rest, axis=1)
        rest = moved
    near, normal, _ = nearest(rest)
    return np.einsum("ij,ij->i", rest - near, normal), side, step < CONVERGED


def inside(points, starts, deform, nearest, weights_at, iterations=ITERATIONS, damping=DAMPING):
    """Per point, whether any start finds it inside the rest body; per start, the points it
    finds inside; and per point, whether some start ended inside without settling.

    A start finds a point inside where its fixed point is inside, and also where it has not
    settled but its last two steps were both inside: a vertex between two parts, inside one
    and then the other."""
    hits, unsettled = [], np.zeros(len(points), dtype=bool)
    for start in starts:
        side, before, converged = fixed_point(points, start, deform, nearest, weights_at, iterations, damping)
        behind = side < -INSIDE
        hits.append(behind & (converged | (before < -INSIDE)))
        unsettled |= behind & ~converged
    return np.logical_or.reduce(hits), hits, unsettled


def bone_starts(count, bone_count, bones):
    """One start per bone in ``bones``: all ``count`` points starting from that bone's matrix
    alone (weights ``(count, bone_count)``)."""
    starts = []
    for bone in bones:
        weights = np.zeros((count, bone_count))
        weights[:, bone] = 1.0
        starts.append(weights)
    return starts
