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

The elbow's hinge (``keep_hinges``). ``R_s C`` points every bone where the source's points, but
the upper arm's twist about its own direction comes from the two rests' rolls, not from the
actor's elbow: the target's forearm then bends about an axis some way off its own hinge (about
28 degrees on CMU capture onto the sample rig), a bend plus a twist. Where the source's elbow is
bent enough to define a plane, the upper arm is turned about its own direction until the hinge
it carries is across the plane of the source's upper arm and forearm, and the forearm about its
own direction until its local rotation is a turn about the hinge alone; no bone's direction
changes. Near a straight elbow (no plane) the two turns fade out to none (``HINGE_BLEND``). The
hinge is found from the target's rest positions and its front (``hinge_axis``), not its rolls.
"""
import numpy as np

_EPS = 1e-12
# The hinge is kept in full from this bend of the source's elbow (degrees) and not at all below
# the first: a weight rising smoothly between (no pop), where the bend's plane becomes defined.
HINGE_BLEND = (10.0, 25.0)
# A target rest elbow bent at least this much (degrees) has its hinge across the plane of its two
# bones; a straighter one's is across the upper arm and the character's front (``hinge_axis``).
HINGE_BENT_REST = 3.0
FRONT = np.array([0.0, -1.0, 0.0])  # Blender's front, where a skeleton gives no other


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


def retarget(source_rest, source_pose, target_rest, target_parents, bone_map, hinges=None, forward=FRONT):
    """Target local rotations (target bone -> (..., 3, 3)) following the source's world pose.

    ``bone_map``: source bone -> target bone; ``source_rest``/``target_rest``: bone -> world rest
    frame; ``source_pose``: source bone -> posed world frame(s). Bones the map leaves out, or
    whose source has no pose, stay at rest relative to their parent. ``hinges`` (target forearm
    -> upper arm): elbows kept on the target's hinge (``keep_hinges``, with the target's
    ``forward``); the stack is one clip.
    """
    posed = {}
    for source_bone, target_bone in bone_map.items():
        if source_bone in source_pose and target_bone in target_rest and source_bone in source_rest:
            correction = rest_corrections(source_rest[source_bone], target_rest[target_bone])
            posed[target_bone] = np.asarray(source_pose[source_bone], dtype=float) @ correction
    if hinges:
        posed = keep_hinges(posed, target_rest, target_parents, hinges, forward)
    return local_rotations(target_rest, target_parents, posed)


def hinge_axis(upper_rest, fore_rest, forward=FRONT, bent_rest=HINGE_BENT_REST):
    """The target's elbow hinge from its rest frames (3, 3) and the character's ``forward``
    (world): the unit axis, in the forearm's rest frame, about which a positive turn flexes the
    forearm.

    A rest elbow bent by at least ``bent_rest`` degrees: the normal of the plane of the two rest
    directions (rigs are built with the elbow slightly flexed to give that plane). A straighter
    one: the axis across the upper arm and the forward direction, ``upper x forward`` (the elbow's
    crease faces forward in a T or A rest: it flexes towards the front), taken perpendicular to
    the forearm. Either way the sense is the one that turns the forearm towards the front (the
    rest bend's own sense when that bend is up or down). From rest positions only, whatever the
    bones' rolls; an arm along ``forward`` at rest falls back to the forearm's local X."""
    upper_rest = np.asarray(upper_rest, dtype=float)
    fore_rest = np.asarray(fore_rest, dtype=float)
    along_u, along_f = upper_rest[:, 1], fore_rest[:, 1]
    forward = _unit(forward)
    normal = np.cross(along_u, along_f)
    sine = float(np.linalg.norm(normal))
    if np.degrees(np.arctan2(sine, float(along_u @ along_f))) >= bent_rest:
        axis = normal / sine
        front = float(np.cross(axis, along_u) @ forward)
        if abs(front) > 0.1 * float(np.linalg.norm(np.cross(along_u, forward))) and front < 0.0:
            axis = -axis
    else:
        axis = np.cross(along_u, forward)
        axis = axis - (axis @ along_f) * along_f
        if np.linalg.norm(axis) < 0.1:
            return np.array([1.0, 0.0, 0.0])
        axis = axis / np.linalg.norm(axis)
    return fore_rest.T @ axis


def hinge_weight(bend, blend=HINGE_BLEND):
    """How much of the hinge is kept at an elbow bend of ``bend`` radians: 0 below ``blend[0]``
    degrees, 1 above ``blend[1]``, smoothstep between (continuous with its slope)."""
    low, high = np.radians(blend[0]), np.radians(blend[1])
    s = np.clip((np.asarray(bend, dtype=float) - low) / (high - low), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def keep_hinge(upper, fore, upper_rest, fore_rest, axis, blend=HINGE_BLEND):
    """The posed world frames (..., 3, 3) of an upper arm and its forearm, each turned about its
    own direction so that the forearm bends about its hinge ``axis`` (forearm rest frame,
    ``hinge_axis``) alone. Returns ``(upper, fore)``. The stack is one clip, in time order
    (flattened, for more than one leading axis).

    The forearm's local rotation, ``P^T upper^T fore`` with ``P = upper_rest^T fore_rest``, is
    then a turn about ``axis`` alone wherever the elbow is bent ``blend[1]`` degrees or more; the
    turns fade out below that (``hinge_weight``) and are none below ``blend[0]``, where the plane
    of the two bones is not defined. The upper arm's turn makes the hinge it carries
    perpendicular to the forearm's direction (across the bones' plane, for a hinge perpendicular
    to the upper arm). There are two such turns, half a turn apart: each run of frames bent past
    ``blend[0]`` takes the one nearer the frames as they came on most of the run (weighted by
    the bend), and follows it continuously through the run (through a hyperextension too), so
    that nothing pops within a run however the bend's plane moves; between runs the turns are
    none."""
    upper = np.asarray(upper, dtype=float)
    fore = np.asarray(fore, dtype=float)
    shape = np.broadcast_shapes(upper.shape, fore.shape)
    upper = np.broadcast_to(upper, shape).reshape(-1, 3, 3)
    fore = np.broadcast_to(fore, shape).reshape(-1, 3, 3)
    rest_pair = _t(np.asarray(upper_rest, dtype=float)) @ np.asarray(fore_rest, dtype=float)
    along_u, along_f = upper[:, :, 1], fore[:, :, 1]
    cosine = np.sum(along_u * along_f, axis=-1)
    across = along_f - cosine[:, None] * along_u  # the forearm's direction across the upper arm
    sine = np.linalg.norm(across, axis=-1)
    weight = hinge_weight(np.arctan2(sine, cosine), blend)
    bent = weight > 0.0
    across = across / np.maximum(sine, _EPS)[:, None]
    normal = np.cross(along_u, across)
    hinge = upper @ (rest_pair @ _unit(axis))  # the hinge the upper arm carries now
    lean = np.sum(hinge * along_u, axis=-1)  # its part along the upper arm: the same after any turn
    hinge_across = hinge - lean[:, None] * along_u
    width = np.linalg.norm(hinge_across, axis=-1)
    # The turned hinge is perpendicular to the forearm: its part across the upper arm is at
    # angle gamma from ``across`` (90 degrees for a hinge perpendicular to the upper arm), on
    # the side of the bones' plane ``side`` says.
    cos_gamma = np.clip(-lean * cosine / np.maximum(width * sine, _EPS), -1.0, 1.0)
    sin_gamma = np.sqrt(1.0 - cos_gamma * cos_gamma)
    inside = bent & np.concatenate([[False], bent[:-1]])  # a bent frame after a bent one
    run = np.cumsum(bent & ~inside)  # runs of bent frames, numbered from 1
    first = np.maximum.accumulate(np.where(bent & ~inside, np.arange(len(bent)), 0))
    # The plane's normal, its sign kept from frame to frame through each run (it turns over
    # where the forearm passes the upper arm's line: a hyperextending elbow).
    turns_over = np.sum(normal[1:] * normal[:-1], axis=-1) < 0.0
    flips = np.cumprod(np.where(inside & np.concatenate([[False], turns_over]), -1.0, 1.0))
    normal = normal * (flips * flips[first])[:, None]
    nearer = np.bincount(run, weights=weight * np.sum(hinge_across * normal, axis=-1))
    side = np.where(nearer[run] >= 0.0, 1.0, -1.0)
    wanted = cos_gamma[:, None] * across + (side * sin_gamma)[:, None] * normal
    upper_turn = _unwrap_runs(np.where(bent, _signed_angle(hinge_across, wanted, along_u), 0.0), inside, first)
    carried = axis_angle_matrix(along_u, upper_turn) @ upper @ rest_pair
    turned_hinge = lean[:, None] * along_u + width[:, None] * wanted
    forearm = axis_angle_matrix(turned_hinge, _signed_angle(carried[:, :, 1], along_f, turned_hinge)) @ carried
    fore_turn = _unwrap_runs(np.where(bent, _signed_angle(fore[:, :, 0], forearm[:, :, 0], along_f), 0.0), inside, first)
    return ((axis_angle_matrix(along_u, weight * upper_turn) @ upper).reshape(shape),
            (axis_angle_matrix(along_f, weight * fore_turn) @ fore).reshape(shape))


def _unwrap_runs(angles, inside, first):
    """``angles`` (radians, -pi..pi; 0 off the runs) made continuous along each run of frames
    (``inside``: a frame continuing a run; ``first``: the first frame of each frame's run), each
    run starting from its own first value."""
    step = np.diff(angles, prepend=angles[:1])
    fix = np.where(inside, (step + np.pi) % (2.0 * np.pi) - np.pi - step, 0.0)
    total = np.cumsum(fix)
    return angles + total - total[first]


def keep_hinges(posed, target_rest, target_parents, hinges, forward=FRONT, blend=HINGE_BLEND):
    """``posed`` (target bone -> posed world frames) with each elbow of ``hinges`` (forearm ->
    upper arm) kept on its hinge (``keep_hinge``, the hinge from ``hinge_axis`` with the
    character's ``forward``). A pair is left as it is unless both bones are posed, the upper arm
    is above the forearm, and no bone between them is posed (a bone between that stays at rest
    relative to its parent carries the forearm as the rest does). Returns a new dict."""
    out = dict(posed)
    for fore, upper in hinges.items():
        if fore not in posed or upper not in posed or fore not in target_rest or upper not in target_rest:
            continue
        between, parent = [], target_parents.get(fore)
        while parent is not None and parent != upper and parent not in between:
            between.append(parent)
            parent = target_parents.get(parent)
        if parent != upper or any(b in posed for b in between):
            continue
        axis = hinge_axis(target_rest[upper], target_rest[fore], forward)
        out[upper], out[fore] = keep_hinge(posed[upper], posed[fore], target_rest[upper], target_rest[fore], axis, blend)
    return out


def off_hinge_angle(local, axis):
    """The angle (radians) from each local rotation (..., 3, 3) to the nearest turn about
    ``axis`` alone: ``2 asin |v - (v.a) a|`` for its quaternion ``(w, v)``, whose dot with the
    nearest such turn is ``sqrt(w^2 + (v.a)^2)``."""
    v = matrices_to_quaternions(local)[..., 1:]
    axis = _unit(axis)
    off = v - np.sum(v * axis, axis=-1, keepdims=True) * axis
    return 2.0 * np.arcsin(np.clip(np.linalg.norm(off, axis=-1), 0.0, 1.0))


def twist_angle(local):
    """The twist (radians, -pi..pi) of each local rotation (..., 3, 3) about the bone's own y
    axis, from its swing-twist decomposition."""
    q = matrices_to_quaternions(local)
    angle = 2.0 * np.arctan2(q[..., 2], q[..., 0])
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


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


def _signed_angle(a, b, axis):
    """The angle turning ``a`` towards ``b`` about the unit ``axis`` (stacks of 3-vectors, taken
    in the plane perpendicular to ``axis``), in -pi..pi."""
    a = a - np.sum(a * axis, axis=-1, keepdims=True) * axis
    b = b - np.sum(b * axis, axis=-1, keepdims=True) * axis
    return np.arctan2(np.sum(np.cross(a, b) * axis, axis=-1), np.sum(a * b, axis=-1))


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)
