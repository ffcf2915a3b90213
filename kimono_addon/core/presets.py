"""Skeleton presets: which bone of a skeleton carries each limb, detected from bone names.

Every preset names its bones by a shared *role*: the Kinect v2 ``JointType`` name of the joint
at the bone's head (``ShoulderLeft`` is the upper arm, from shoulder to elbow; ``ElbowLeft`` the
forearm), plus ``ClavicleLeft``/``ClavicleRight`` which Kinect does not have. A bone map between
two skeletons pairs the bones of the roles both presets found.
"""
import re
from dataclasses import dataclass, field

SIDES = ("Left", "Right")

# Roles and the bone each preset gives them. ``{s}`` is "Left"/"Right", ``{l}`` is "L"/"R",
# ``{side}`` is "left"/"right".
_ROLES = {
    #  role              CMU BVH             Mixamo            Rigify          MakeHuman        Kinect v2
    "SpineBase":       ("Hips",            "Hips",           "spine",        "root",          "SpineBase"),
    "SpineMid":        ("Spine",           "Spine1",         "spine.002",    "spine03",       "SpineMid"),
    "SpineShoulder":   ("Spine1",          "Spine2",         "spine.003",    "spine01",       "SpineShoulder"),
    "Neck":            ("Neck",            "Neck",           "spine.004",    "neck01",        "Neck"),
    "Head":            ("Head",            "Head",           "spine.006",    "head",          "Head"),
    "Clavicle{s}":     ("{s}Shoulder",     "{s}Shoulder",    "shoulder.{l}", "clavicle.{l}",  None),
    "Shoulder{s}":     ("{s}Arm",          "{s}Arm",         "upper_arm.{l}", "upperarm01.{l}", "Shoulder{s}"),
    "Elbow{s}":        ("{s}ForeArm",      "{s}ForeArm",     "forearm.{l}",  "lowerarm01.{l}", "Elbow{s}"),
    "Wrist{s}":        ("{s}Hand",         "{s}Hand",        "hand.{l}",     "wrist.{l}",     "Wrist{s}"),
    "Hip{s}":          ("{s}UpLeg",        "{s}UpLeg",       "thigh.{l}",    "upperleg01.{l}", "Hip{s}"),
    "Knee{s}":         ("{s}Leg",          "{s}Leg",         "shin.{l}",     "lowerleg01.{l}", "Knee{s}"),
    "Ankle{s}":        ("{s}Foot",         "{s}Foot",        "foot.{l}",     "foot.{l}",      "Ankle{s}"),
    "Foot{s}":         ("{s}ToeBase",      "{s}ToeBase",     "toe.{l}",      "toe1-1.{l}",    None),
}
_COLUMNS = ("cmu", "mixamo", "rigify", "makehuman", "kinect")
# Bones every skeleton must have for a preset to fit: the arms drive the kimono.
ARM_ROLES = tuple(f"{j}{s}" for s in SIDES for j in ("Shoulder", "Elbow"))


def _expand(template_roles, column):
    roles = {}
    for role, names in template_roles.items():
        name = names[column]
        if name is None:
            continue
        for side in SIDES if "{s}" in role else (None,):
            if side is None:
                roles[role] = name
            else:
                roles[role.format(s=side)] = name.format(s=side, l=side[0], side=side.lower())
    return roles


@dataclass(frozen=True)
class Preset:
    name: str
    label: str
    roles: dict  # role -> bone name (without prefix)
    prefixes: tuple = ("",)  # tried in order; the one that finds most bones wins
    extra_bones: tuple = field(default=())  # names that only this preset uses, to tell presets apart

    def bones(self, prefix=""):
        return {role: prefix + bone for role, bone in self.roles.items()}


PRESETS = {
    "CMU": Preset("CMU", "CMU BVH (LeftArm, LeftForeArm)", _expand(_ROLES, 0), extra_bones=("LowerBack", "LHipJoint", "Neck1")),
    "MIXAMO": Preset("MIXAMO", "Mixamo (mixamorig:LeftArm)", _expand(_ROLES, 1), prefixes=("mixamorig:", ""),
                     extra_bones=("Spine2",)),
    "RIGIFY": Preset("RIGIFY", "Rigify (upper_arm.L, DEF-/ORG-)", _expand(_ROLES, 2), prefixes=("", "DEF-", "ORG-")),
    "MAKEHUMAN": Preset("MAKEHUMAN", "MakeHuman default rig (upperarm01.L)", _expand(_ROLES, 3)),
    "KINECT": Preset("KINECT", "Kinect v2 JointType names", _expand(_ROLES, 4)),
}

_MIXAMO_PREFIX = re.compile(r"^mixamorig\d*:")


@dataclass
class Detection:
    preset: str  # "" when nothing fits
    prefix: str
    bones: dict  # role -> bone name found in the skeleton
    missing: list  # the preset's bone names not found (with the prefix)
    message: str


def _normalise(names):
    # Mixamo files from other tools number the namespace (mixamorig1:, mixamorig2:).
    out = {}
    for name in names:
        out[name] = name
        match = _MIXAMO_PREFIX.match(name)
        if match:
            out.setdefault("mixamorig:" + name[match.end():], name)
    return out


def detect(bone_names, preset=None):
    """Which preset fits these bone names best (or how ``preset`` fits), and the bones it found.

    A preset fits when it finds both arms (upper arm and forearm on each side). Ties go to the
    preset whose own extra bones are present (CMU's ``LowerBack`` versus Mixamo's ``Spine2``).
    """
    present = _normalise(bone_names)
    candidates = [PRESETS[preset]] if preset else list(PRESETS.values())
    best = None
    for candidate in candidates:
        for prefix in candidate.prefixes:
            wanted = candidate.bones(prefix)
            found = {role: present[name] for role, name in wanted.items() if name in present}
            arms = sum(role in found for role in ARM_ROLES)
            extra = sum(prefix + b in present for b in candidate.extra_bones)
            score = (arms, len(found), extra)
            if best is None or score > best[0]:
                best = (score, candidate, prefix, found, wanted)
    (arms, count, _), candidate, prefix, found, wanted = best
    missing = [name for role, name in wanted.items() if role not in found]
    if arms < len(ARM_ROLES):
        arm_missing = [wanted[r] for r in ARM_ROLES if r not in found]
        listed = ", ".join(arm_missing)
        if preset:
            message = f"the skeleton is not a {candidate.label} skeleton: bones not found: {listed}"
        else:
            message = (f"unknown skeleton: no preset finds both arms; closest is {candidate.label}, "
                       f"whose bones not found are: {listed}")
        return Detection("", prefix, found, missing, message)
    message = f"{candidate.label}: {count} of {len(wanted)} bones found"
    if missing:
        message += " (not found: " + ", ".join(missing) + ")"
    return Detection(candidate.name, prefix, found, missing, message)


def bone_map(source_names, target_names, source_preset=None, target_preset=None):
    """Source bone -> target bone for every role both skeletons have, with both detections.

    Raises ``ValueError`` with the detection's message when either skeleton is unknown.
    """
    source = detect(source_names, source_preset)
    if not source.preset:
        raise ValueError(f"source: {source.message}")
    target = detect(target_names, target_preset)
    if not target.preset:
        raise ValueError(f"target: {target.message}")
    mapping = {source.bones[role]: target.bones[role] for role in source.bones if role in target.bones}
    return mapping, source, target
