"""The example poses (target shapes) and the validation poses of the T -> A motion.

Angles are anatomical, in the T rest pose: shoulder *adduction* lowers the arm in the
frontal plane (rotation about the world front-back axis), elbow *flexion* swings the
forearm forward (about the world vertical axis in the rest pose; as a local rotation of
the forearm it rides along with the upper arm).  Quaternions written out are the bones'
local pose rotations (pose_bone.rotation_quaternion, w x y z) relative to rest.
"""
import math

JOINTS = {
    # joint: (bone, side)
    "ShoulderLeft": ("LeftArm", "Left"),
    "ShoulderRight": ("RightArm", "Right"),
    "ElbowLeft": ("LeftForeArm", "Left"),
    "ElbowRight": ("RightForeArm", "Right"),
}
SHOULDER_ANGLES = [13, 26, 39, 52, 65]   # degrees below horizontal
ELBOW_ANGLES = [20, 40, 60, 80]          # degrees of flexion
# D between neighbours = (spacing/2 in rad)^2; threshold ~1.85x that
THRESHOLDS = {
    "ShoulderLeft": 0.024, "ShoulderRight": 0.024,   # 13 deg spacing: D = 0.0129
    "ElbowLeft": 0.056, "ElbowRight": 0.056,         # 20 deg spacing: D = 0.0305
}

# validation: both arms, intermediate angles, some elbow bend (deg)
#   name: (left adduction, right adduction, left flexion, right flexion)
VALIDATION = {
    "V1_A20": (20, 20, 0, 0),
    "V2_A33_E15": (33, 33, 15, 15),
    "V3_A45": (45, 45, 0, 0),
    "V4_A45_E30": (45, 45, 30, 30),
    "V5_A58_E10": (58, 58, 10, 10),
    "V6_L30E50_R50": (30, 50, 50, 0),
    "V7_L55_R25E35": (55, 25, 0, 35),
    "V8_A8_E70": (8, 8, 70, 70),
    "V9_A62_E45": (62, 62, 45, 45),
}


def _local(arm, bone, q_world):
    R = arm.data.bones[bone].matrix_local.to_quaternion()
    q = R.inverted() @ q_world @ R
    q.normalize()
    if q.w < 0:
        q.negate()
    return q


def shoulder_q(arm, side, deg):
    a = math.radians(deg)
    from mathutils import Quaternion, Vector  # Blender's (the armature's rest frames are)

    axis = Vector((0, 1, 0)) if side == "Left" else Vector((0, -1, 0))
    return _local(arm, side + "Arm", Quaternion(axis, a))


def elbow_q(arm, side, deg):
    b = math.radians(deg)
    from mathutils import Quaternion, Vector

    axis = Vector((0, 0, -1)) if side == "Left" else Vector((0, 0, 1))
    return _local(arm, side + "ForeArm", Quaternion(axis, b))


def _ql(q):
    return [round(float(c), 6) for c in q]


def database(arm):
    out = []
    for joint, angles, fn in (("ShoulderLeft", SHOULDER_ANGLES, shoulder_q),
                              ("ShoulderRight", SHOULDER_ANGLES, shoulder_q),
                              ("ElbowLeft", ELBOW_ANGLES, elbow_q),
                              ("ElbowRight", ELBOW_ANGLES, elbow_q)):
        bone, side = JOINTS[joint]
        for d in angles:
            q = _ql(fn(arm, side, d))
            name = f"{joint}_{d}"
            out.append(dict(name=name, joint=joint, bone=bone, angle_deg=d,
                            rotation=q, pose={bone: q}, shape=f"targets/{name}.obj.gz"))
    return out


def validation(arm):
    out = []
    for name, (al, ar, el, er) in VALIDATION.items():
        pose = {}
        if al:
            pose["LeftArm"] = _ql(shoulder_q(arm, "Left", al))
        if ar:
            pose["RightArm"] = _ql(shoulder_q(arm, "Right", ar))
        if el:
            pose["LeftForeArm"] = _ql(elbow_q(arm, "Left", el))
        if er:
            pose["RightForeArm"] = _ql(elbow_q(arm, "Right", er))
        out.append(dict(name=name, pose=pose, shape=f"validation/{name}.obj.gz",
                        angles_deg=dict(shoulder_left=al, shoulder_right=ar,
                                        elbow_left=el, elbow_right=er)))
    return out


def manifest(targets):
    return {
        "format": 1,
        "obj_up": "Y",
        "joints": {j: {"bone": JOINTS[j][0], "threshold": THRESHOLDS[j], "region": j}
                   for j in JOINTS},
        "targets": [{
            "name": t["name"], "joint": t["joint"],
            "rotation": {"quaternion": t["rotation"]},
            "shape": t["shape"], "space": "posed",
            "pose": {b: {"quaternion": q} for b, q in t["pose"].items()},
        } for t in targets],
    }


def validation_json(valid):
    return {
        "format": 1,
        "obj_up": "Y",
        "space": "posed",
        "base": "base.blend",
        "rest_shape": "kimono_rest.obj.gz",
        "note": "Poses of the T->A motion that are NOT in manifest.json; bones not listed "
                "are at rest.  Quaternions: pose_bone.rotation_quaternion (w x y z).",
        "poses": [{"name": v["name"], "shape": v["shape"],
                   **{k: v[k] for k in ("angles_deg", "source") if k in v},
                   "pose": {b: {"quaternion": q} for b, q in v["pose"].items()}}
                  for v in valid],
    }


# Validation poses from real capture: frames of the sample clip, retargeted onto the sample
# armature the way ``evaluate`` reads them (the four arm bones; the others at rest).
REAL_CLIP = "cmu_01_01.bvh"
REAL_BONES = ("LeftArm", "RightArm", "LeftForeArm", "RightForeArm")
REAL_COUNT = 14


def spread_frames(rotations, count, holds=None):
    """Up to ``count`` frame indices of ``rotations`` (bone -> (N, 4) ``wxyz``) as unlike each other
    and the rest pose as the clip allows (fewer when it has fewer distinct poses): one at a time,
    the frame whose nearest pose among those picked (and rest) is farthest, a pose's distance
    being its largest bone turn. With ``holds`` (frame index -> whether the body holds that
    pose), a frame it refuses is never picked; it is asked only of the frames about to be.
    Deterministic (ties: the earliest frame)."""
    import numpy as np

    from kimono_addon.core import quaternion as qn

    stack = np.stack([qn.as_unit(np.asarray(rotations[b], dtype=float)) for b in sorted(rotations)], axis=1)

    def turns_to(q):  # (N,) largest bone turn from every frame to pose q (bones, 4), degrees
        dots = np.abs(np.einsum("nbk,bk->nb", stack, q))
        return np.degrees(2.0 * np.arccos(np.clip(dots, -1.0, 1.0))).max(axis=1)

    nearest = turns_to(np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (stack.shape[1], 1)))
    refused = np.zeros(len(stack), dtype=bool)
    picked = []
    while len(picked) < min(int(count), len(stack)):
        frame = int(np.argmax(np.where(refused, -1.0, nearest)))
        if refused[frame] or nearest[frame] <= 1e-6:  # every frame left is refused, picked already or rest
            break
        if holds is not None and not holds(frame):
            refused[frame] = True
            continue
        picked.append(frame)
        nearest = np.minimum(nearest, turns_to(stack[frame]))
    return sorted(picked)


def real_validation(rotations, frame_numbers, count=REAL_COUNT, holds=None):
    """The real-capture validation poses: ``spread_frames`` of ``rotations`` (bone -> per-frame
    ``wxyz``), named by their clip frame (``frame_numbers``), of those the body holds (``holds``:
    a pose {bone: wxyz} -> whether it does)."""
    def pose_of(index):
        return {b: _ql(rotations[b][index]) for b in REAL_BONES}

    out = []
    for index in spread_frames(rotations, count, None if holds is None else (lambda index: holds(pose_of(index)))):
        frame = int(frame_numbers[index])
        name = f"R{frame:04d}"
        out.append(dict(name=name, pose=pose_of(index), shape=f"validation/{name}.obj.gz",
                        source=f"{REAL_CLIP} frame {frame} (retargeted at 24 fps)"))
    return out


# The database that covers real motion ("reach"): the left side simulated, the right mirrored.
#
# Shoulder: where the upper arm points, on rings around the arm hanging down (the pose real
# capture spends most of its time in, whatever the clip), every REACH_STEP degrees, as far as
# the body holds the arm (``arm_reaches``), and below them the lowest the body holds it
# (LOW_EXAMPLES): straight down the skinned arm is 37 mm inside the torso, so the poses between
# are covered by the nearest example. Twist none (the joints compare by swing and twist apart).
# Elbow: the forearm's flexion every ELBOW_STEP degrees up to ELBOW_MAX, its plane anywhere in
# a band about the rig's own hinge (forward, azimuth 90 in the forearm's local X -> Z) to up
# (180): skeletons differ in how their rest pose turns the upper arm (palms down or forward),
# which turns the elbow's plane by as much once retargeted; not folded into the chest
# (``elbow_reaches``).
REACH_STEP = 22.5
# (degrees from hanging down, degrees about it from straight out (0) towards the front (90)):
# the lowest the body holds the arm, on a 5-degree grid, one direction at a time (the bound of
# kimono_lab.assets.check; 5 degrees lower it does not, tests/assets checks): a little forward
# of straight out from 5 degrees, out and back or forward from 10, straight back from 20. They
# are nearer hanging down than ``arm_reaches``, which is kept simple and errs on the safe side,
# lets the rings come. What they add to the coverage of real motion is measured by
# scripts/body_check.py (bench/body.json, assets/kimono/README.md).
LOW_EXAMPLES = ((5.0, 15.0), (10.0, -45.0), (10.0, 75.0), (20.0, -90.0))
LOW_RING = min(down for down, _ in LOW_EXAMPLES)  # the nearest an example comes to hanging down
ELBOW_STEP, ELBOW_MAX = 25.0, 150.0
ELBOW_BAND = (80.0, 160.0)  # degrees of azimuth about the forearm, from its local +X (down) to +Z (forward)
REACH_THRESHOLDS = {"Shoulder": 0.07, "Elbow": 0.088}  # ~1.8x the D between neighbours (swing only)
REACH_TWIST_WEIGHT = 0.1
# Measured on the sample body (its Corrective Smooth on), every REACH_STEP and LOW_RING
# direction, by the bound of kimono_lab.assets.check (tests/assets holds it at every example):
# within 20 degrees of hanging down the arm clears the torso when it points about 5 degrees or
# more out to the side (CLEAR_OUT) or well forward; behind the back and below the shoulder only
# out to the side; elsewhere when it does not point across the body, except forward, just past
# the middle. Fitted to the directions measured, on the safe side.
CLEAR_OUT = 0.09  # the direction's outward part: about 5 degrees out from the body's side
LOW = 0.94  # the direction's downward part within 20 degrees of hanging down
FORWARD_LOW = 0.15  # low, the forward part that clears the torso (about 9 degrees forward)
BEHIND = -0.5  # the forward part of a direction behind the back
FORWARD, ACROSS = 0.5, -0.12  # further up: the forward part past which a little across (7 degrees) is clear
EPSILON = 1e-6


def arm_reaches(direction):
    """Whether the sample body holds a left upper arm pointing along world ``direction`` (x out
    to the left, -y forward, z up): the arm clear of the torso and the head, the shoulder's skin
    not overstretched (see CLEAR_OUT)."""
    lateral, forward, down = float(direction[0]), -float(direction[1]), -float(direction[2])
    if lateral >= CLEAR_OUT:
        return True
    if down > LOW:
        return lateral >= -EPSILON and forward >= FORWARD_LOW
    if forward < BEHIND and down > EPSILON:
        return False
    return lateral >= -EPSILON or (forward > FORWARD and lateral >= ACROSS)


def elbow_reaches(flexion, azimuth):
    """Whether the sample body holds the forearm bent by ``flexion`` degrees in the plane at
    ``azimuth`` (the shoulder at rest): folded past 125 degrees in a plane below 100 the hand
    goes into the front of the shoulder (scripts/body_check.py measures it at 150 degrees)."""
    return not (flexion > 125.0 and azimuth < 100.0)


def arm_direction(arm, rotation, side="Left"):
    """Where ``side``'s upper arm points (world) at its local ``rotation`` (w x y z), its parents at rest."""
    from mathutils import Quaternion, Vector

    bone = arm.data.bones[side + "Arm"]
    frame = bone.matrix_local.to_quaternion()
    return (frame @ Quaternion(rotation) @ frame.inverted()) @ (bone.matrix_local.to_3x3() @ Vector((0, 1, 0))).normalized()


def _shortest(a, b):
    from mathutils import Vector

    a, b = Vector(a).normalized(), Vector(b).normalized()
    return a.rotation_difference(b)


def hanging_direction(down, azimuth):
    """The world direction (a left arm: x out, -y forward, z up) ``down`` degrees from hanging
    straight down, ``azimuth`` degrees about it from straight out towards the front."""
    from mathutils import Vector

    swing, turn = math.radians(down), math.radians(azimuth)
    return Vector((math.sin(swing) * math.cos(turn), -math.sin(swing) * math.sin(turn), -math.cos(swing)))


def low_directions():
    """The directions of LOW_EXAMPLES (``hanging_direction``)."""
    return [hanging_direction(down, azimuth) for down, azimuth in LOW_EXAMPLES]


def reach_shoulder(arm, side="Left"):
    """The shoulder's example rotations (local ``wxyz``), rest-relative, of ``side``'s upper arm:
    LOW_EXAMPLES, then the grid's rings outward from hanging down."""
    import numpy as np
    from mathutils import Quaternion, Vector

    from kimono_addon.core import example_poses

    bone = arm.data.bones[side + "Arm"]
    rest = (bone.matrix_local.to_3x3() @ Vector((0, 1, 0))).normalized()
    down = Vector((0, 0, -1))
    centre = _shortest((0, 1, 0), down)  # the grid's +Y (its centre) onto the arm hanging down
    rings = [centre @ (Quaternion(q) @ Vector((0, 1, 0))) for q in example_poses.swing_grid(REACH_STEP, 180.0)]
    out = []
    # Not the rest pose itself: its shape is the Basis (mode fitted blends rest as an example
    # already), and an example simulated there anew settles a few millimetres off the drape, so
    # at rest the garment would move.
    rings = [d for d in rings if d.angle(rest) > math.radians(1.0)]
    for direction in low_directions() + [d for d in rings if arm_reaches(d)]:
        if side != "Left":
            direction = Vector((-direction.x, direction.y, direction.z))
        out.append(_ql(_local(arm, side + "Arm", _shortest(rest, direction))))
    return [tuple(np.round(q, 6)) for q in out]


def reach_elbow():
    """The elbow's example rotations (local ``wxyz`` of the forearm): flexion rings across the band."""
    from kimono_addon.core import example_poses

    low, high = ELBOW_BAND
    out = []
    flexion = ELBOW_STEP
    while flexion <= ELBOW_MAX + 1e-9:
        arc = (high - low) * math.sin(math.radians(flexion))
        count = max(1, int(math.ceil(arc / ELBOW_STEP))) + 1
        for k in range(count):
            azimuth = low + (high - low) * k / (count - 1)
            if elbow_reaches(flexion, azimuth):
                out.append(_ql(example_poses.from_swing_twist(flexion, azimuth)))
        flexion += ELBOW_STEP
    return out


def reach_database(arm):
    """The left side's examples of the reach database, as ``database`` gives them."""
    from kimono_addon.core import example_poses

    out, taken = [], set()
    for joint, bone, rotations in (("ShoulderLeft", "LeftArm", reach_shoulder(arm)),
                                   ("ElbowLeft", "LeftForeArm", reach_elbow())):
        for q in rotations:
            name = example_poses.example_name(joint, q, taken)
            taken.add(name)
            out.append(dict(name=name, joint=joint, bone=bone, rotation=list(q), pose={bone: list(q)},
                            shape=f"targets/{name}.obj.gz"))
    return out
