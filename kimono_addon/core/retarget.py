"""Transferring a pose between two skeletons by bone name, in world terms.

Each source bone's world rotation away from its own rest is applied to the target bone of the
same name, about the target's rest orientation; target bones without a source stay at rest
relative to their parent. Rotations are 3x3 matrices in one shared world frame.
"""
import numpy as np


def transfer_rotations(source_rest, source_pose, target_rest, target_parents):
    """Local rotations (bone -> 3x3) for the target skeleton.

    ``source_rest`` / ``source_pose``: bone -> world rotation of the source bone at rest and posed.
    ``target_rest``: bone -> world rotation of the target bone at rest, listed parents first;
    ``target_parents``: bone -> parent name or None.
    """
    posed_world = {}
    local = {}
    for bone, rest in target_rest.items():
        parent = target_parents.get(bone)
        if parent is None:
            follow = rest  # at rest, relative to the armature
        else:
            follow = posed_world[parent] @ target_rest[parent].T @ rest
        if bone in source_pose and bone in source_rest:
            delta = source_pose[bone] @ source_rest[bone].T
            world = delta @ rest
        else:
            world = follow
        local[bone] = follow.T @ world
        posed_world[bone] = world
    return {bone: _orthonormal(m) for bone, m in local.items()}


def _orthonormal(m):
    u, _, vt = np.linalg.svd(m)
    r = u @ vt
    if np.linalg.det(r) < 0:
        u[:, -1] *= -1
        r = u @ vt
    return r
