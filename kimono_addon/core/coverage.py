"""How well a joint's examples cover a motion: per frame, how far the joint is from its nearest
example, and where the database is weakest. Pure numpy.

The measure is the angle between where the bone points and where it points in the nearest
example (its swing; the twist about the bone not counted), in degrees: what a user sees as
"the arm is 30 degrees from any example". ``full`` counts the whole rotation instead.
"""
import numpy as np

from . import quaternion as qn

BONE_AXIS = np.array([0.0, 1.0, 0.0])  # a bone points along its local +Y


def bone_directions(rotations):
    """Where the bone points (its local +Y turned by each rotation): (N, 3) unit vectors."""
    q = qn.as_unit(np.asarray(rotations, dtype=float).reshape(-1, 4))
    w, x, y, z = q.T
    # The second column of each rotation matrix: R @ (0, 1, 0).
    return np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], axis=1)


def angles_to_examples(rotations, examples, full=False):
    """(N, K) degrees from each rotation to each example: bone directions, or whole rotations."""
    rotations = qn.as_unit(np.asarray(rotations, dtype=float).reshape(-1, 4))
    examples = qn.as_unit(np.asarray(examples, dtype=float).reshape(-1, 4))
    if full:
        dots = np.abs(rotations @ examples.T)
        return np.degrees(2.0 * np.arccos(np.clip(dots, -1.0, 1.0)))
    cosines = bone_directions(rotations) @ bone_directions(examples).T
    return np.degrees(np.arccos(np.clip(cosines, -1.0, 1.0)))


def nearest(rotations, examples, full=False):
    """Per rotation: degrees to the nearest example and its index (inf and -1 without examples)."""
    rotations = np.asarray(rotations, dtype=float).reshape(-1, 4)
    if len(examples) == 0:
        return np.full(len(rotations), np.inf), np.full(len(rotations), -1)
    angles = angles_to_examples(rotations, examples, full)
    index = np.argmin(angles, axis=1)
    return angles[np.arange(len(rotations)), index], index


REST_IS_EXAMPLE = {"fitted"}  # the modes whose blend holds the rest pose as an example (the Basis)


def examples_of(targets, joint, mode):
    """The rotations a joint's coverage is measured against: its targets' (objects with ``joint``
    and ``rotation``), and the rest pose too in a mode that blends it as an example."""
    rotations = [tuple(t.rotation) for t in targets if t.joint == joint]
    return rotations + [tuple(qn.IDENTITY)] if mode in REST_IS_EXAMPLE else rotations


def to_database(rotations, examples, full=False):
    """Per rotation, degrees to the nearest example; to the rest pose while there is none (the
    garment has its own shape there: skinning alone is what a joint without examples gives)."""
    examples = np.asarray(examples, dtype=float).reshape(-1, 4)
    return nearest(rotations, examples if len(examples) else qn.IDENTITY, full)[0]


def suggest(rotations, examples, count=3, separation=15.0, full=False):
    """The frames (indices into ``rotations``) where the database is weakest, farthest first, each
    at least ``separation`` degrees from the others picked and from every example: one at a
    time, the frame farthest from every example and every frame picked so far. A joint with no
    examples yet is measured from its rest pose (``to_database``): its first suggestion is the
    frame farthest from rest."""
    rotations = np.asarray(rotations, dtype=float).reshape(-1, 4)
    if not len(rotations):
        return []
    distance = to_database(rotations, examples, full)
    picked = []
    for _ in range(int(count)):
        candidate = int(np.argmax(distance))
        if distance[candidate] < separation:
            break
        picked.append(candidate)
        # A picked pose counts as an example from now on: its neighbourhood is covered.
        distance = np.minimum(distance, angles_to_examples(rotations, rotations[candidate], full)[:, 0])
    return picked
