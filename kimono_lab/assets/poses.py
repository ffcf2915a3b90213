"""The example poses (target shapes) and the validation poses of the T -> A motion.

Angles are anatomical, in the T rest pose: shoulder *adduction* lowers the arm in the
frontal plane (rotation about the world front-back axis), elbow *flexion* swings the
forearm forward (about the world vertical axis in the rest pose; as a local rotation of
the forearm it rides along with the upper arm).  Quaternions written out are the bones'
local pose rotations (pose_bone.rotation_quaternion, w x y z) relative to rest.
"""
import math

from mathutils import Quaternion, Vector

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
    axis = Vector((0, 1, 0)) if side == "Left" else Vector((0, -1, 0))
    return _local(arm, side + "Arm", Quaternion(axis, a))


def elbow_q(arm, side, deg):
    b = math.radians(deg)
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
    """``count`` frame indices of ``rotations`` (bone -> (N, 4) ``wxyz``) as unlike each other and
    the rest pose as the clip allows: one at a time, the frame whose nearest pose among those
    picked (and rest) is farthest, a pose's distance being its largest bone turn. Deterministic
    (ties: the earliest frame)."""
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
