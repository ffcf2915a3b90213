"""A what-if for a cheaper body guard (not shipped): anchors found once, a plane test each frame.
Pure numpy; ``guard_anchors_blender`` runs it as a geometry nodes modifier, and
``guard_check`` measures it beside the add-on's guard. What it found is in docs/fidelity.md
("A guard bound to the skin"): it costs about the shape keys' own frame, but misses cloth that
slides over the body between the poses it was bound at, which is most of what goes inside.

The body is skinned, so a point of its skin follows the bones wherever they go: a garment vertex
that can meet the body needs no search over the whole body each frame, only a look at the few
skin vertices it comes near in some pose (its *anchors*). They are found once, over poses that
span the joints' range (``pick_anchors``); each frame the guard takes, of a vertex's anchors, the
one nearest to it, and where the vertex is behind that skin vertex's tangent plane (less than
``offset`` in front of it) moves it out along the normal (``push_out``): when it is near the
anchor (``near``), where the plane stands for the skin, or, farther, when it lies deep behind
the anchor along its normal (within a cone about it, as cloth that skinning drove into a part
does), not when it is merely behind the plane of skin that curves away (the far side of an arm). Blender's geometry
nodes do that step every frame (``guard_anchors_blender``); ``push_out`` is its readable form,
and the tests hold the two to agree.

Between skin vertices the skin curves away from a vertex's tangent plane: a point the plane puts
``offset`` outside lies outside the true surface by ``offset`` less about d²/2r (d the distance
along the skin to the anchor, r the radius of curvature: on a 13,000-vertex body about 0.5 mm
on an arm), so a 3 mm offset keeps it outside.
"""
import numpy as np

NONE = -1  # an anchor slot left empty


def pick_anchors(indices, scores, rest_positions, count=4, spacing=0.02):
    """Up to ``count`` anchors per garment vertex from its nearest body vertex in each sampled
    pose: ``indices`` and ``scores`` (S, V), the nearest body vertex in pose s (``NONE`` where
    none was near enough) and how close the garment came to it (lower first: its height in front
    of the skin, negative inside). The lowest comes first; after it, one that is at least
    ``spacing`` metres (at rest, ``rest_positions`` of the body) from those taken, so the slots
    go to other places of the body (the torso, the other arm), not to neighbours of one skin
    vertex. Returns (V, count) int32, ``NONE`` padded."""
    indices = np.asarray(indices, dtype=np.int64)
    distances = np.where(indices >= 0, np.asarray(scores, dtype=float), np.inf)
    rest = np.asarray(rest_positions, dtype=float)
    samples, vertices = indices.shape
    anchors = np.full((vertices, count), NONE, dtype=np.int32)
    if samples == 0 or vertices == 0:
        return anchors
    order = np.argsort(distances, axis=0, kind="stable")
    columns = np.arange(vertices)
    taken = np.zeros(vertices, dtype=np.int64)
    for rank in range(samples):
        candidate = indices[order[rank], columns]
        ok = (candidate >= 0) & (taken < count)
        if not ok.any():
            continue
        where = rest[np.maximum(candidate, 0)]
        for slot in range(count):
            held = anchors[:, slot]
            filled = held >= 0
            close = np.linalg.norm(rest[np.maximum(held, 0)] - where, axis=1) < spacing
            ok &= ~(filled & close)
        rows = np.nonzero(ok)[0]
        anchors[rows, taken[rows]] = candidate[rows]
        taken[rows] += 1
    return anchors


NEAR = 0.02  # metres from its anchor within which a vertex behind the plane is inside
CONE = 0.7  # farther, inside when at least this share of its distance is straight behind the skin
REACH = 0.15  # metres: a vertex farther from all its anchors is not tested


def push_out(points, anchors, body_positions, body_normals, offset, reach=REACH, near=NEAR, cone=CONE):
    """Where the guard puts ``points`` (V, 3): each at least ``offset`` in front of the tangent
    plane of its nearest anchor (``anchors`` (V, K) into the posed body's ``body_positions`` and
    ``body_normals``), moved along that normal, where it is inside by the test above (within
    ``near`` of the anchor, or ``cone`` of its distance behind it); a point with no anchor within
    ``reach`` metres stays where it is. The readable form of the geometry nodes the guard runs."""
    points = np.asarray(points, dtype=float)
    out = points.copy()
    anchors = np.asarray(anchors)
    valid = anchors >= 0
    safe = np.maximum(anchors, 0)
    p = np.asarray(body_positions, dtype=float)[safe]  # (V, K, 3)
    n = np.asarray(body_normals, dtype=float)[safe]
    n = n / np.maximum(np.linalg.norm(n, axis=2, keepdims=True), 1e-12)
    gap = np.linalg.norm(points[:, None, :] - p, axis=2)
    gap = np.where(valid, gap, np.inf)
    best = np.argmin(gap, axis=1)
    rows = np.arange(len(points))
    nearest = gap[rows, best]
    bp, bn = p[rows, best], n[rows, best]
    height = np.einsum("ij,ij->i", points - bp, bn)
    move = (nearest < reach) & (height < offset) & ((nearest < near) | (-height > cone * nearest))
    out[move] += (offset - height[move])[:, None] * bn[move]
    return out
