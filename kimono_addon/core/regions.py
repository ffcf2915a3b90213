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


def best_split(weights, gram, cross, ridge=1e-9, keep_totals=True):
    """Each vertex's region weight split anew between the joints whose regions overlap there.

    ``weights`` (V, J) are the current regions. Per vertex, the joints already above 0 there
    share its total ``r`` again as ``x`` (``x >= 0``, ``sum x = r``), chosen so that
    ``x^T G x - 2 b^T x`` is least, with ``gram`` G (V, J, J) and ``cross`` b (V, J): the
    squared error ``sum_c |t_c - sum_j x_j p_cj|^2`` of cases c whose truth ``t_c`` each joint j
    predicts as ``p_cj`` (``G_jk = sum_c p_cj . p_ck``, ``b_j = sum_c p_cj . t_c``). A vertex in
    one region or none keeps its weights. A small pull towards the current split (``ridge``,
    relative to the largest ``G``) decides where the cases cannot tell the joints apart.
    Without ``keep_totals`` each of those joints' weights is free in ``[0, 1]`` instead, and
    they may sum to more than 1 (a what-if: the add-on's regions never count a vertex twice).
    Solved exactly: the least of the solutions, over every way of holding some of the vertex's
    joints at a bound and solving for the others, that come out within the bounds. Returns the
    new (V, J) weights.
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
        candidates = _on_the_simplex(g, b, total) if keep_totals else _in_the_box(g, b)
        for x, feasible in candidates:
            cost = np.einsum("vi,vij,vj->v", x, g, x) - 2.0 * np.einsum("vi,vi->v", b, x)
            better = feasible & (cost < best_cost)
            best[better], best_cost[better] = x[better], cost[better]
        result[np.ix_(rows, joints)] = np.clip(best, 0.0, None)
    return result


def _on_the_simplex(g, b, total):
    """Candidates with ``x >= 0`` and ``sum x = total``: per subset of the joints, the others at 0."""
    m = b.shape[1]
    for subset in range(1, 1 << m):
        chosen = [i for i in range(m) if subset >> i & 1]
        x = np.zeros_like(b)
        x[:, chosen] = _equality_constrained(g[:, chosen][:, :, chosen], b[:, chosen], total)
        yield x, np.all(x >= -1e-12 * total[:, None], axis=1)


def _in_the_box(g, b):
    """Candidates with ``0 <= x <= 1``: per joint free, at 0 or at 1, the free ones solved for."""
    m = b.shape[1]
    for code in range(3 ** m):
        state = [code // 3 ** i % 3 for i in range(m)]  # 0 free, 1 at 0, 2 at 1
        free = [i for i in range(m) if state[i] == 0]
        x = np.zeros_like(b)
        x[:, [i for i in range(m) if state[i] == 2]] = 1.0
        if free:
            fixed = [i for i in range(m) if state[i] != 0]
            rhs = b[:, free] - np.einsum("vij,vj->vi", g[:, free][:, :, fixed], x[:, fixed])
            x[:, free] = np.linalg.solve(g[:, free][:, :, free], rhs[:, :, None])[:, :, 0]
        yield x, np.all((x >= -1e-12) & (x <= 1.0 + 1e-12), axis=1)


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
