"""Joint regions (per-vertex blend weights): generated from a garment's skin weights, and split
anew between overlapping joints where held-out examples say so (``best_split``)."""
import numpy as np


def descendants(bone, parents):
    """``bone`` and every bone below it; ``parents`` maps bone name to parent name (or None)."""
    children = {}
    for child, parent in parents.items():
        children.setdefault(parent, []).append(child)
    found, stack = [], [bone]
    while stack:
        current = stack.pop()
        found.append(current)
        stack.extend(children.get(current, ()))
    return found


def generate_regions(weights, bone_names, joint_bones, parents):
    """Per joint, the share of each vertex's skin weight that lies on the joint's bone or below.

    ``weights`` (V, B) are the garment's deform weights for ``bone_names``; ``joint_bones`` maps
    joint name to its bone. A shoulder's region holds the upper arm and everything outward, an
    elbow's the forearm and outward. Where nested regions overlap, each vertex's regions are scaled
    so that they sum to at most 1 and no vertex is counted twice. Returns {joint: (V,) weights}.
    """
    weights = np.asarray(weights, dtype=float)
    total = weights.sum(axis=1)
    safe_total = np.where(total > 0, total, 1.0)
    column = {name: i for i, name in enumerate(bone_names)}
    raw = {}
    for joint, bone in joint_bones.items():
        columns = [column[b] for b in descendants(bone, parents) if b in column]
        share = weights[:, columns].sum(axis=1) / safe_total if columns else np.zeros(len(weights))
        raw[joint] = np.clip(np.where(total > 0, share, 0.0), 0.0, 1.0)
    overlap = np.maximum(1.0, np.sum(list(raw.values()), axis=0)) if raw else 1.0
    return {joint: share / overlap for joint, share in raw.items()}


def proximity_weights(positions, heads, tails, sharpness=8.0):
    """Stand-in skin weights for an unskinned garment: each vertex leans on the bones nearest to
    it (inverse distance to each bone segment to the power ``sharpness``, normalised).

    ``positions`` (V, 3) and bone ``heads`` / ``tails`` (B, 3) in one space. Returns (V, B).
    """
    positions = np.asarray(positions, dtype=float)
    heads, tails = np.asarray(heads, dtype=float), np.asarray(tails, dtype=float)
    axis = tails - heads
    length2 = np.maximum(np.sum(axis * axis, axis=1), 1e-12)
    along = np.einsum("vbk,bk->vb", positions[:, None, :] - heads[None], axis) / length2
    nearest = heads[None] + np.clip(along, 0.0, 1.0)[..., None] * axis[None]
    distance = np.linalg.norm(positions[:, None, :] - nearest, axis=2)
    # Scale by the closest distance first so the power cannot underflow or overflow.
    closest = np.maximum(distance.min(axis=1, keepdims=True), 1e-9)
    weights = (closest / np.maximum(distance, 1e-9)) ** sharpness
    return weights / weights.sum(axis=1, keepdims=True)


def best_split(weights, gram, cross, ridge=1e-9):
    """Each vertex's region weight split anew between the joints whose regions overlap there.

    ``weights`` (V, J) are the current regions. Per vertex, the joints already above 0 there
    share its total ``r`` again as ``x`` (``x >= 0``, ``sum x = r``), chosen so that
    ``x^T G x - 2 b^T x`` is least, with ``gram`` G (V, J, J) and ``cross`` b (V, J): the
    squared error ``sum_c |t_c - sum_j x_j p_cj|^2`` of cases c whose truth ``t_c`` each joint j
    predicts as ``p_cj`` (``G_jk = sum_c p_cj . p_ck``, ``b_j = sum_c p_cj . t_c``). A vertex in
    one region or none keeps its weights. A small pull towards the current split (``ridge``,
    relative to the largest ``G``) decides where the cases cannot tell the joints apart.
    Solved exactly: the least of the equality-constrained solutions over every subset of the
    vertex's joints that comes out non-negative. Returns the new (V, J) weights.
    """
    weights = np.asarray(weights, dtype=float)
    gram, cross = np.asarray(gram, dtype=float), np.asarray(cross, dtype=float)
    count = weights.shape[1]
    scale = ridge * max(float(np.abs(gram).max(initial=0.0)), 1e-30)
    result = weights.copy()
    support = weights > 0
    patterns = support.astype(np.int64) @ (1 << np.arange(count, dtype=np.int64))
    for pattern in np.unique(patterns):
        joints = [j for j in range(count) if pattern >> j & 1]
        if len(joints) < 2:
            continue
        rows = np.flatnonzero(patterns == pattern)
        current = weights[np.ix_(rows, joints)]
        total = current.sum(axis=1)
        g = gram[rows][:, joints][:, :, joints] + scale * np.eye(len(joints))
        b = cross[np.ix_(rows, joints)] + scale * current
        best, best_cost = current.copy(), np.full(len(rows), np.inf)
        for subset in range(1, 1 << len(joints)):
            chosen = [i for i in range(len(joints)) if subset >> i & 1]
            x = np.zeros_like(current)
            x[:, chosen] = _equality_constrained(g[:, chosen][:, :, chosen], b[:, chosen], total)
            cost = np.einsum("vi,vij,vj->v", x, g, x) - 2.0 * np.einsum("vi,vi->v", b, x)
            better = np.all(x >= -1e-12 * total[:, None], axis=1) & (cost < best_cost)
            best[better], best_cost[better] = x[better], cost[better]
        result[np.ix_(rows, joints)] = np.clip(best, 0.0, None)
    return result


def _equality_constrained(g, b, total):
    """Per row, the ``x`` minimising ``x^T g x - 2 b^T x`` with ``sum x = total`` (KKT system)."""
    rows, m = b.shape
    if m == 1:
        return total[:, None].copy()
    system = np.zeros((rows, m + 1, m + 1))
    system[:, :m, :m] = 2.0 * g
    system[:, :m, m] = system[:, m, :m] = 1.0
    rhs = np.concatenate([2.0 * b, total[:, None]], axis=1)
    return np.linalg.solve(system, rhs[:, :, None])[:, :m, 0]
