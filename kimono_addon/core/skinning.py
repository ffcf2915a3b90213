"""Linear-blend skinning as Blender's Armature modifier does it, and its per-vertex inverse.

Matrices are 4x4 affine, column-vector convention (``M @ [x, y, z, 1]``), as in ``mathutils``.
"""
import numpy as np

# Blender's Armature modifier leaves a vertex alone when its deform weights sum to no more.
MIN_TOTAL_WEIGHT = 1e-4


def forward_kinematics(rest, parents, local):
    """Armature-space pose matrices from bone-local ones.

    ``rest`` (B, 4, 4): each bone's rest matrix in armature space (``bone.matrix_local``);
    ``parents`` (B,): parent index or -1, parents listed before their children;
    ``local`` (B, 4, 4): each bone's pose relative to its rest (``pose_bone.matrix_basis``).
    Returns ``pose_bone.matrix`` for every bone (no constraints).
    """
    rest = np.asarray(rest, dtype=float)
    local = np.asarray(local, dtype=float)
    pose = np.empty_like(rest)
    for b, p in enumerate(parents):
        if p < 0:
            pose[b] = rest[b] @ local[b]
        else:
            if p >= b:
                raise ValueError(f"bone {b}'s parent {p} is not listed before it")
            pose[b] = pose[p] @ np.linalg.inv(rest[p]) @ rest[b] @ local[b]
    return pose


def deform_matrices(rest, pose, object_to_armature=None):
    """Per bone, the matrix taking a rest vertex to its posed place: ``pose @ rest^-1``.

    With ``object_to_armature`` (the garment's matrix in the armature's space), the result acts on
    the garment's own coordinates, as the modifier applies it.
    """
    deform = np.asarray(pose, dtype=float) @ np.linalg.inv(np.asarray(rest, dtype=float))
    if object_to_armature is not None:
        to_arm = np.asarray(object_to_armature, dtype=float)
        deform = np.linalg.inv(to_arm) @ deform @ to_arm
    return deform


def blend_matrices(weights, deform):
    """Per vertex ``sum_b w_b M_b`` with weights normalised to sum 1 (as Blender does);
    vertices with no deform weight get the identity."""
    weights = np.asarray(weights, dtype=float)
    total = weights.sum(axis=1)
    skinned = total > MIN_TOTAL_WEIGHT
    normalised = np.where(skinned[:, None], weights / np.where(skinned, total, 1.0)[:, None], 0.0)
    blended = np.einsum("vb,bij->vij", normalised, np.asarray(deform, dtype=float))
    blended[~skinned] = np.eye(4)
    return blended


def skin(rest_positions, blended):
    """Posed positions of rest vertices (V, 3) under per-vertex matrices (V, 4, 4)."""
    rest_positions = np.asarray(rest_positions, dtype=float)
    return np.einsum("vij,vj->vi", blended[:, :3, :3], rest_positions) + blended[:, :3, 3]


def unskin(posed_positions, blended):
    """Rest positions that ``skin`` takes to ``posed_positions``: per vertex the inverse of the blend."""
    posed_positions = np.asarray(posed_positions, dtype=float)
    rhs = (posed_positions - blended[:, :3, 3])[..., None]
    return np.linalg.solve(blended[:, :3, :3], rhs)[..., 0]


def rotation_matrix4(q):
    """4x4 pose matrix of a pure rotation (quaternion ``wxyz``)."""
    from .quaternion import to_matrix

    m = np.eye(4)
    m[:3, :3] = to_matrix(q)
    return m
