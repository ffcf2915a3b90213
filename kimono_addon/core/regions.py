"""Joint regions (per-vertex blend weights) generated from a garment's skin weights."""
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
