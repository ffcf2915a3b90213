"""Making one skeleton follow another's world pose, whatever their rest poses and bone rolls.

Rotations are 3x3 matrices in one shared world frame (the columns are the bone's x, y, z axes;
y points from head to tail, as in Blender). Every function takes a single matrix (3, 3) or a
stack (..., 3, 3), e.g. one per frame.

The model. A skeleton's bone ``b`` posed in the world has the frame ``R[b] = F[b] O[b]``: ``F`` is
the limb's frame in the world (the same for the same pose whoever carries it) and ``O`` the
skeleton's own constant roll of its bone about the limb (a twist about y). At rest
``R_rest[b] = F_rest[b] O[b]``: two skeletons' rests differ in ``F_rest`` (T or A) and in ``O``.

We take the two rests to differ by the shortest swing ``S[b]`` of the bone's direction from the
source's rest direction onto the target's, ``F_t_rest = S F_s_rest``: exact when the rests differ
by turning limbs (T versus A turns the arms about the forward axis), and it fixes the twist of
the rest difference to none, so what twist remains between the two rest frames is the roll.
Then the target bone's frame for the source's posed frame is

    R_t[b] = R_s[b] C[b],   C[b] = R_s_rest[b]^T S[b]^T R_t_rest[b]      (``rest_corrections``)

which is ``F[b] O_t[b]``: the source's rest pose and roll cancel out. The target's local rotation
(the pose bone's rotation relative to its rest, relative to its parent) follows from the posed
parent: ``L[b] = R_t_rest[b]^T R_t_rest[p] R_t[p]^T R_t[b]`` (``local_rotations``).

A source with joint positions only (a Kinect recording) gives bone directions; the target's
frame is then its rest frame swung onto the direction (``swing_onto``), without twist.
"""
import numpy as np

_EPS = 1e-12


def shortest_rotation(a, b):
    """The rotation of smallest angle turning direction ``a`` onto ``b`` (stacks of 3-vectors).

    Opposite directions turn by 180 degrees about an axis perpendicular to ``a``.
    """
    a = _unit(a)
    b = _unit(b)
    cross = np.cross(a, b)
    dot = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    sin = np.linalg.norm(cross, axis=-1)
    # Axis: the cross product, or for (anti)parallel directions any perpendicular of a.
    helper = np.where(np.abs(a[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    perpendicular = _unit(np.cross(a, helper))
    axis = np.where(sin[..., None] > 1e-9, cross / np.maximum(sin, _EPS)[..., None], perpendicular)
    angle = np.arctan2(sin, dot)
    return axis_angle_matrix(axis, angle)


def axis_angle_matrix(axis, angle):
    """Rodrigues' formula over stacks: ``axis`` (..., 3) unit, ``angle`` (...) radians."""
    axis = _unit(axis)
    x, y, z = np.moveaxis(axis, -1, 0)
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    return np.stack([
        np.stack([c + x * x * t, x * y * t - z * s, x * z * t + y * s], axis=-1),
        np.stack([y * x * t + z * s, c + y * y * t, y * z * t - x * s], axis=-1),
        np.stack([z * x * t - y * s, z * y * t + x * s, c + z * z * t], axis=-1),
    ], axis=-2)


def rest_corrections(source_rest, target_rest):
    """``C = R_s_rest^T S^T R_t_rest`` per mapped bone: the constant right factor taking the
    source bone's posed world frame to the target bone's. Both arguments: stacks (..., 3, 3)."""
    source_rest = np.asarray(source_rest, dtype=float)
    target_rest = np.asarray(target_rest, dtype=float)
    swing = shortest_rotation(source_rest[..., :, 1], target_rest[..., :, 1])
    return orthonormal(_t(source_rest) @ _t(swing) @ target_rest)


def swing_onto(target_rest, direction):
    """The target's rest frame turned by the shortest rotation whose y axis is ``direction``."""
    target_rest = np.asarray(target_rest, dtype=float)
    return shortest_rotation(target_rest[..., :, 1], direction) @ target_rest


def local_rotations(target_rest, parents, posed_world):
    """Local rotations (bone -> stack of 3x3) of the target skeleton from world frames.

    ``target_rest``: bone -> world rest frame (3, 3), parents listed before children;
    ``parents``: bone -> parent name or None; ``posed_world``: bone -> posed world frame(s) for
    the bones that follow a source (any stack shape, the same for all). Other bones stay at rest
    relative to their parent (local identity) and carry their children along.
    """
    shape = None
    for frames in posed_world.values():
        shape = np.shape(frames)[:-2]
        break
    if shape is None:
        return {}
    world = {}
    local = {}
    identity = np.broadcast_to(np.eye(3), shape + (3, 3))
    for bone, rest in target_rest.items():
        rest = np.asarray(rest, dtype=float)
        parent = parents.get(bone)
        if parent is None or parent not in world:
            follow = np.broadcast_to(rest, shape + (3, 3))  # the parent (or the armature) at rest
        else:
            follow = world[parent] @ (_t(np.asarray(target_rest[parent])) @ rest)
        if bone in posed_world:
            world[bone] = orthonormal(np.asarray(posed_world[bone], dtype=float))
            local[bone] = orthonormal(_t(follow) @ world[bone])
        else:
            world[bone] = follow
            local[bone] = identity
    return local


def retarget(source_rest, source_pose, target_rest, target_parents, bone_map):
    """Target local rotations (target bone -> (..., 3, 3)) following the source's world pose.

    ``bone_map``: source bone -> target bone; ``source_rest``/``target_rest``: bone -> world rest
    frame; ``source_pose``: source bone -> posed world frame(s). Bones the map leaves out, or
    whose source has no pose, stay at rest relative to their parent.
    """
    posed = {}
    for source_bone, target_bone in bone_map.items():
        if source_bone in source_pose and target_bone in target_rest and source_bone in source_rest:
            correction = rest_corrections(source_rest[source_bone], target_rest[target_bone])
            posed[target_bone] = np.asarray(source_pose[source_bone], dtype=float) @ correction
    return local_rotations(target_rest, target_parents, posed)


def matrices_to_quaternions(m):
    """Unit quaternions ``wxyz`` (w >= 0) of a stack of rotation matrices, vectorised."""
    m = np.asarray(m, dtype=float)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    candidates = np.stack([
        np.stack([1 + trace, m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], -1),
        np.stack([m[:, 2, 1] - m[:, 1, 2], 1 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2], m[:, 0, 1] + m[:, 1, 0],
                  m[:, 0, 2] + m[:, 2, 0]], -1),
        np.stack([m[:, 0, 2] - m[:, 2, 0], m[:, 0, 1] + m[:, 1, 0], 1 + m[:, 1, 1] - m[:, 0, 0] - m[:, 2, 2],
                  m[:, 1, 2] + m[:, 2, 1]], -1),
        np.stack([m[:, 1, 0] - m[:, 0, 1], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1],
                  1 + m[:, 2, 2] - m[:, 0, 0] - m[:, 1, 1]], -1),
    ], axis=1)
    pick = np.argmax(np.stack([trace, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], -1), axis=-1)
    q = candidates[np.arange(len(m)), pick]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q.reshape(shape + (4,))


def continuous_quaternions(q):
    """Flip signs along the first axis (frames) so that neighbours are on the same hemisphere:
    ``q`` and ``-q`` are the same rotation, but interpolating between them swings the long way."""
    q = np.array(q, dtype=float)
    if len(q) < 2:
        return q
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    flips = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    q[1:] *= flips[..., None]
    return q


def orthonormal(m):
    """The nearest rotation to each matrix of a stack (polar decomposition by SVD)."""
    m = np.asarray(m, dtype=float)
    u, _, vt = np.linalg.svd(m)
    det = np.linalg.det(u @ vt)
    u = u.copy()
    u[..., :, -1] *= np.where(det < 0, -1.0, 1.0)[..., None]
    return u @ vt


def _t(m):
    return np.swapaxes(m, -1, -2)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)
