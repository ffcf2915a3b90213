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
        "poses": [{"name": v["name"], "shape": v["shape"], "angles_deg": v["angles_deg"],
                   "pose": {b: {"quaternion": q} for b, q in v["pose"].items()}}
                  for v in valid],
    }
