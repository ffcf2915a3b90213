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


def spread_frames(rotations, count):
    """Up to ``count`` frame indices of ``rotations`` (bone -> (N, 4) ``wxyz``) as unlike each other
    and the rest pose as the clip allows (fewer when it has fewer distinct poses): one at a time,
    the frame whose nearest pose among those picked (and rest) is farthest, a pose's distance
    being its largest bone turn. Deterministic (ties: the earliest frame)."""
    import numpy as np

    from kimono_addon.core import quaternion as qn

    stack = np.stack([qn.as_unit(np.asarray(rotations[b], dtype=float)) for b in sorted(rotations)], axis=1)

    def turns_to(q):  # (N,) largest bone turn from every frame to pose q (bones, 4), degrees
        dots = np.abs(np.einsum("nbk,bk->nb", stack, q))
        return np.degrees(2.0 * np.arccos(np.clip(dots, -1.0, 1.0))).max(axis=1)

    nearest = turns_to(np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (stack.shape[1], 1)))
    picked = []
    for _ in range(min(int(count), len(stack))):
        frame = int(np.argmax(nearest))
        if nearest[frame] <= 1e-6:  # every frame left is a pose picked already (or rest)
            break
        picked.append(frame)
        nearest = np.minimum(nearest, turns_to(stack[frame]))
    return sorted(picked)


def real_validation(rotations, frame_numbers, count=REAL_COUNT):
    """The real-capture validation poses: ``spread_frames`` of ``rotations`` (bone -> per-frame
    ``wxyz``), named by their clip frame (``frame_numbers``)."""
    out = []
    for index in spread_frames(rotations, count):
        frame = int(frame_numbers[index])
        name = f"R{frame:04d}"
        pose = {b: _ql(rotations[b][index]) for b in REAL_BONES}
        out.append(dict(name=name, pose=pose, shape=f"validation/{name}.obj.gz",
                        source=f"{REAL_CLIP} frame {frame} (retargeted at 24 fps)"))
    return out


# The database that covers real motion ("reach"): the left side simulated, the right mirrored.
#
# Shoulder: where the upper arm points, on rings around the arm hanging down (the pose real
# capture spends most of its time in, whatever the clip), every REACH_STEP degrees, as far as
# the arm reaches (``arm_reaches``); twist none (the joints compare by swing and twist apart).
# Elbow: the forearm's flexion every ELBOW_STEP degrees up to ELBOW_MAX, its plane anywhere in
# a band about the rig's own hinge (forward, azimuth 90 in the forearm's local X -> Z) to up
# (180): skeletons differ in how their rest pose turns the upper arm (palms down or forward),
# which turns the elbow's plane by as much once retargeted.
REACH_STEP = 22.5
ELBOW_STEP, ELBOW_MAX = 25.0, 150.0
ELBOW_BAND = (80.0, 160.0)  # degrees of azimuth about the forearm, from its local +X (down) to +Z (forward)
REACH_THRESHOLDS = {"Shoulder": 0.07, "Elbow": 0.088}  # ~1.8x the D between neighbours (swing only)
REACH_TWIST_WEIGHT = 0.1


def arm_reaches(direction):
    """Whether a left upper arm can point along world ``direction`` (x out to the left, -y
    forward, z up) without going through the body: not far across the chest, not into the
    torso unless in front of it, not far behind the back."""
    lateral, forward, down = float(direction[0]), -float(direction[1]), -float(direction[2])
    if lateral < -0.6 or forward < -0.75:
        return False
    return not (lateral < 0.0 and forward < 0.2 and down > -0.3)


def _shortest(a, b):
    from mathutils import Vector

    a, b = Vector(a).normalized(), Vector(b).normalized()
    return a.rotation_difference(b)


def reach_shoulder(arm, side="Left"):
    """The shoulder's example rotations (local ``wxyz``), rest-relative, of ``side``'s upper arm."""
    import numpy as np
    from mathutils import Quaternion, Vector

    from kimono_addon.core import example_poses

    bone = arm.data.bones[side + "Arm"]
    rest = (bone.matrix_local.to_3x3() @ Vector((0, 1, 0))).normalized()
    down = Vector((0, 0, -1))
    centre = _shortest((0, 1, 0), down)  # the grid's +Y (its centre) onto the arm hanging down
    out = []
    for q in example_poses.swing_grid(REACH_STEP, 180.0):
        direction = centre @ (Quaternion(q) @ Vector((0, 1, 0)))
        if not arm_reaches(direction if side == "Left" else Vector((-direction.x, direction.y, direction.z))):
            continue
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
        out += [_ql(example_poses.from_swing_twist(flexion, low + (high - low) * k / (count - 1))) for k in range(count)]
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
