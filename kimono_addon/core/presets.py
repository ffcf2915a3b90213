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
# ``{side}`` is "left"/"right", ``{x}`` is "l"/"r".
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
# More conventions, the same roles. The same word can mean another bone: Biovision's and SMPL's
# ``LeftShoulder`` / ``left_shoulder`` is the upper arm, CMU's and VRM's the clavicle, so a
# preset only fits when its arm bones also chain the right way (``_broken_link``).
_MORE_ROLES = {
    # role: Biovision BVH, 3ds Max Biped, Unreal mannequin, VRM humanoid, SMPL / SMPL-X, Daz Genesis
    "SpineBase": ("Hips", "Pelvis", "pelvis", "Hips", "pelvis", "hip"),
    "SpineMid": ("Chest", "Spine", "spine_01", "Spine", "spine2", "abdomenUpper"),
    "SpineShoulder": ("Chest2", "Spine1", "spine_03", "UpperChest", "spine3", "chestUpper"),
    "Neck": ("Neck", "Neck", "neck_01", "Neck", "neck", "neckLower"),
    "Head": ("Head", "Head", "head", "Head", "head", "head"),
    "Clavicle{s}": ("{s}Collar", "{l} Clavicle", "clavicle_{x}", "{s}Shoulder", "{side}_collar", "{x}Collar"),
    "Shoulder{s}": ("{s}Shoulder", "{l} UpperArm", "upperarm_{x}", "{s}UpperArm", "{side}_shoulder", "{x}ShldrBend"),
    "Elbow{s}": ("{s}Elbow", "{l} Forearm", "lowerarm_{x}", "{s}LowerArm", "{side}_elbow", "{x}ForearmBend"),
    "Wrist{s}": ("{s}Wrist", "{l} Hand", "hand_{x}", "{s}Hand", "{side}_wrist", "{x}Hand"),
    "Hip{s}": ("{s}Hip", "{l} Thigh", "thigh_{x}", "{s}UpperLeg", "{side}_hip", "{x}ThighBend"),
    "Knee{s}": ("{s}Knee", "{l} Calf", "calf_{x}", "{s}LowerLeg", "{side}_knee", "{x}Shin"),
    "Ankle{s}": ("{s}Ankle", "{l} Foot", "foot_{x}", "{s}Foot", "{side}_ankle", "{x}Foot"),
    "Foot{s}": (None, "{l} Toe0", "ball_{x}", "{s}Toes", "{side}_foot", "{x}Toe"),
}
# Daz splits upper arm and forearm into a bend bone and a twist bone below it: a clip's limb
# turns in full (bend, then twist) at the twist bone, so that is the one read in a source.
_DAZ_TWIST = {"Shoulder{s}": "{x}ShldrTwist", "Elbow{s}": "{x}ForearmTwist", "Hip{s}": "{x}ThighTwist"}
_COLUMNS = ("cmu", "mixamo", "rigify", "makehuman", "kinect")
# Bones every skeleton must have for a preset to fit: the arms drive the kimono.
ARM_ROLES = tuple(f"{j}{s}" for s in SIDES for j in ("Shoulder", "Elbow"))
# Each arm's chain, from the body out: a bone found for a role must descend from the one before.
ARM_CHAINS = tuple(tuple(f"{j}{s}" for j in ("Clavicle", "Shoulder", "Elbow", "Wrist")) for s in SIDES)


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
                roles[role.format(s=side)] = name.format(s=side, l=side[0], side=side.lower(), x=side[0].lower())
    return roles


@dataclass(frozen=True)
class Preset:
    name: str
    label: str
    roles: dict  # role -> bone name (without prefix)
    prefixes: tuple = ("",)  # tried in order; the one that finds most bones wins
    extra_bones: tuple = field(default=())  # names that only this preset uses, to tell presets apart
    source_roles: dict = field(default_factory=dict)  # role -> the bone read instead in a clip (a twist bone)

    def bones(self, prefix=""):
        return {role: prefix + bone for role, bone in self.roles.items()}


PRESETS = {
    "CMU": Preset("CMU", "CMU BVH (LeftArm, LeftForeArm)", _expand(_ROLES, 0), extra_bones=("LowerBack", "LHipJoint", "Neck1")),
    "MIXAMO": Preset("MIXAMO", "Mixamo (mixamorig:LeftArm)", _expand(_ROLES, 1), prefixes=("mixamorig:", ""),
                     extra_bones=("Spine2",)),
    "RIGIFY": Preset("RIGIFY", "Rigify (upper_arm.L, DEF-/ORG-)", _expand(_ROLES, 2), prefixes=("", "DEF-", "ORG-")),
    "MAKEHUMAN": Preset("MAKEHUMAN", "MakeHuman default rig (upperarm01.L)", _expand(_ROLES, 3)),
    "KINECT": Preset("KINECT", "Kinect v2 JointType names", _expand(_ROLES, 4)),
    "BIOVISION": Preset("BIOVISION", "Biovision / Motion Analysis BVH (LeftCollar, LeftShoulder, LeftElbow)",
                        _expand(_MORE_ROLES, 0)),
    "BIPED": Preset("BIPED", "3ds Max Biped (Bip01 L UpperArm)", _expand(_MORE_ROLES, 1),
                    prefixes=("Bip01 ", "Bip001 ")),
    "UNREAL": Preset("UNREAL", "Unreal Engine mannequin (upperarm_l)", _expand(_MORE_ROLES, 2)),
    "VRM": Preset("VRM", "VRM humanoid (LeftUpperArm, J_Bip_L_UpperArm)", _expand(_MORE_ROLES, 3)),
    "SMPL": Preset("SMPL", "SMPL / SMPL-X joints (left_shoulder is the upper arm)", _expand(_MORE_ROLES, 4)),
    "VROID": Preset("VROID", "VRoid (J_Bip_L_UpperArm)", {
        role: "J_Bip_" + (f"{bone[0]}_{bone.removeprefix('Left').removeprefix('Right')}" if role.endswith(SIDES)
                          else "C_" + bone)
        for role, bone in _expand(_MORE_ROLES, 3).items()}),
    "DAZ": Preset("DAZ", "Daz Genesis (lShldrBend, lForearmBend)", _expand(_MORE_ROLES, 5),
                  source_roles=_expand({k: (v,) for k, v in _DAZ_TWIST.items()}, 0)),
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
    # Mixamo files from other tools number the namespace (mixamorig1:, mixamorig2:); VRM's own
    # names are camelCase (leftUpperArm) where exporters capitalise them: a name also matches
    # regardless of case when no bone has it exactly.
    out = {}
    for name in names:
        out[name] = name
        match = _MIXAMO_PREFIX.match(name)
        if match:
            out.setdefault("mixamorig:" + name[match.end():], name)
    for name in list(out):
        out.setdefault(name.lower(), out[name])
    return out


def _find(present, name):
    return present.get(name, present.get(name.lower()))


def _ancestors(name, parents):
    seen = []
    parent = parents.get(name)
    while parent is not None and parent not in seen:
        seen.append(parent)
        parent = parents.get(parent)
    return seen


def _broken_link(found, parents):
    """Where an arm's bones found do not descend one from the other, body outwards
    (``ARM_CHAINS``): "B is not below A", or None when they all do."""
    for chain in ARM_CHAINS:
        bones = [found[role] for role in chain if role in found]
        for a, b in zip(bones, bones[1:]):
            if a not in _ancestors(b, parents):
                return f"{b} is not below {a}"
    return None


def detect(bone_names, preset=None, parents=None, heads=None):
    """Which preset fits these bone names best (or how ``preset`` fits), and the bones it found.

    A preset fits when it finds both arms (upper arm and forearm on each side) and, given the
    skeleton's ``parents`` (bone -> parent bone or None), when they chain body outwards: the
    same name means different bones in different conventions. Ties go to the preset whose own
    extra bones are present (CMU's ``LowerBack`` versus Mixamo's ``Spine2``). When no preset
    fits and the rest ``heads`` (bone -> world position, Z up) are given too, the arms are found
    from the hierarchy alone (``detect_structure``).
    """
    present = _normalise(bone_names)
    candidates = [PRESETS[preset]] if preset else list(PRESETS.values())
    best = closest = None
    for candidate in candidates:
        for prefix in candidate.prefixes:
            wanted = candidate.bones(prefix)
            found = {role: _find(present, name) for role, name in wanted.items() if _find(present, name)}
            named = sum(role in found for role in ARM_ROLES)
            broken = _broken_link(found, parents) if parents is not None else None
            extra = sum(prefix + b in present for b in candidate.extra_bones)
            entry = ((0 if broken else named, len(found), extra), candidate, prefix, found, wanted, broken)
            if best is None or entry[0] > best[0]:
                best = entry
            if closest is None or (named, len(found), extra) > closest[0]:
                closest = ((named, len(found), extra),) + entry[1:]
    (arms, count, _), candidate, prefix, found, wanted, _ = best
    missing = [name for role, name in wanted.items() if role not in found]
    if arms < len(ARM_ROLES):
        if not preset and parents is not None and heads is not None:
            structure = detect_structure(bone_names, parents, heads)
            if structure.preset:
                return structure
        _, candidate, prefix, found, wanted, broken = closest
        missing = [name for role, name in wanted.items() if role not in found]
        arm_missing = [wanted[r] for r in ARM_ROLES if r not in found]
        if broken and not arm_missing:
            listed = f"none, but its arms do not chain from the body to the hand ({broken})"
        else:
            listed = ", ".join(arm_missing)
        if preset:
            message = f"the skeleton is not a {candidate.label} skeleton: bones not found: {listed}"
        else:
            message = (f"unknown skeleton: no preset finds both arms; closest is {candidate.label}, "
                       f"whose bones not found are: {listed}; give a bone map (--bone-map MAP.json, or the "
                       "Retarget panel's map)")
        return Detection("", prefix, found, missing, message)
    message = f"{candidate.label}: {count} of {len(wanted)} bones found"
    if missing:
        message += " (not found: " + ", ".join(missing) + ")"
    return Detection(candidate.name, prefix, found, missing, message)


def bone_map(source_names, target_names, source_preset=None, target_preset=None, source_parents=None,
             target_parents=None, source_heads=None, target_heads=None):
    """Source bone -> target bone for every role both skeletons have, with both detections.

    Raises ``ValueError`` with the detection's message when either skeleton is unknown.
    """
    source = detect(source_names, source_preset, source_parents, source_heads)
    if not source.preset:
        raise ValueError(f"source: {source.message}")
    target = detect(target_names, target_preset, target_parents, target_heads)
    if not target.preset:
        raise ValueError(f"target: {target.message}")
    present = _normalise(source_names)
    reads = PRESETS[source.preset].source_roles if source.preset in PRESETS else {}
    mapping = {}
    for role, bone in source.bones.items():
        if role in target.bones:
            # A twist bone below the found one turns the limb in full: read it instead.
            twist = _find(present, source.prefix + reads[role]) if role in reads else None
            mapping[twist or bone] = target.bones[role]
    return mapping, source, target


STRUCTURE = "STRUCTURE"  # Detection.preset when the arms were found from the hierarchy


def detect_structure(bone_names, parents, heads):
    """Both arms of a humanoid found from its hierarchy and rest positions, whatever its bones
    are called: the branches off the body that start above the hips and reach farthest to
    either side are the arms; along each, body outwards, the hand is the first bone the fingers
    branch from (or the branch's last bone), the forearm and upper arm the two before it and a
    clavicle the one before those; the spine runs from the root to the bone both arms hang from.
    The character's left is up x forward, forward from the
    feet's toes when there are any, else Blender's -Y. One bone per segment is assumed (twist
    bones need a preset or a bone map). ``Detection.preset`` is ``STRUCTURE``, or "" when the
    skeleton has no two arms."""
    import numpy as np

    names = [n for n in bone_names if n in heads]
    children = {n: [] for n in names}
    for name in names:
        parent = parents.get(name)
        if parent in children:
            children[parent].append(name)
    size = {}

    def subtree(name):
        if name not in size:
            size[name] = 1 + sum(subtree(c) for c in children[name])
        return size[name]

    def chain(name):
        out = [name]
        while children[out[-1]]:
            out.append(max(sorted(children[out[-1]]), key=subtree))
        return out

    position = {n: np.asarray(heads[n], dtype=float) for n in names}
    roots = [n for n in names if parents.get(n) not in children]
    if not roots:
        return Detection("", "", {}, [], "no root bone")
    root = max(sorted(roots), key=subtree)
    heights = np.array([position[n][2] for n in names])
    low, top = float(position[root][2]), float(heights.max())
    forward = _forward(names, children, position, low)
    left = np.cross([0.0, 0.0, 1.0], forward)
    starts = [c for n in names if len(children[n]) >= 2 for c in children[n]]
    arms = []
    for start in sorted(starts):
        bones = chain(start)
        if len(bones) < 3 or position[start][2] < low + 0.25 * (top - low):
            continue
        reach = float(np.dot(position[bones[-1]] - position[root], left))
        arms.append((reach, bones))
    if len(arms) < 2 or max(a[0] for a in arms) <= 0 or min(a[0] for a in arms) >= 0:
        return Detection("", "", {}, [], "no two arms found from the hierarchy: branches off the body above the hips, "
                                         "reaching out to either side")
    found = {}
    for side, (_, bones) in (("Left", max(arms, key=lambda a: a[0])), ("Right", min(arms, key=lambda a: a[0]))):
        hand = next((i for i in range(2, len(bones)) if len(children[bones[i]]) >= 2), len(bones) - 1)
        found[f"Wrist{side}"], found[f"Elbow{side}"], found[f"Shoulder{side}"] = bones[hand], bones[hand - 1], bones[hand - 2]
        if hand >= 3:
            found[f"Clavicle{side}"] = bones[hand - 3]
    # The spine: the root up to the bone both arms hang from (the arms' local turns are relative
    # to it, so it is followed too), its middle bone between.
    left_up = [found["ShoulderLeft"]] + _ancestors(found["ShoulderLeft"], parents)
    right_up = set(_ancestors(found["ShoulderRight"], parents))
    common = next((b for b in left_up if b in right_up), None)
    if common is not None and common in children:
        spine = [common] + [b for b in _ancestors(common, parents) if b in children]
        spine.reverse()  # root first
        found["SpineBase"] = spine[0]
        if len(spine) > 1:
            found["SpineShoulder"] = spine[-1]
        if len(spine) > 2:
            found["SpineMid"] = spine[1:-1][len(spine[1:-1]) // 2]
    listed = "; ".join(f"{s}: " + " > ".join(found[f"{r}{s}"] for r in ("Clavicle", "Shoulder", "Elbow", "Wrist")
                                             if f"{r}{s}" in found) for s in SIDES)
    return Detection(STRUCTURE, "", found, [], f"no preset fits; arms found from the hierarchy ({listed})")


def facing(bone_names, parents, heads):
    """The character's forward (horizontal unit vector, Z up) from its rest ``heads`` (bone ->
    world position) and ``parents``: as ``detect_structure`` finds it, from the feet's toes when
    there are any, else Blender's front, -Y."""
    import numpy as np

    names = [n for n in bone_names if n in heads]
    if not names:
        return np.array([0.0, -1.0, 0.0])
    children = {n: [] for n in names}
    for name in names:
        if parents.get(name) in children:
            children[parents[name]].append(name)
    position = {n: np.asarray(heads[n], dtype=float) for n in names}
    roots = sorted(n for n in names if parents.get(n) not in children)
    if not roots:
        return np.array([0.0, -1.0, 0.0])
    descendants = {n: 0 for n in names}
    for name in names:  # each bone counts once for every ancestor (cycles are cut off)
        seen, parent = {name}, parents.get(name)
        while parent in children and parent not in seen:
            descendants[parent] += 1
            seen.add(parent)
            parent = parents.get(parent)
    root = max(roots, key=lambda n: descendants[n])  # the body's root, as detect_structure takes it
    return _forward(names, children, position, float(position[root][2]))


def _forward(names, children, position, low):
    """The character's forward (horizontal unit vector): the mean step from a foot to its toe
    (bones ending near the floor, below a tenth of the hips' height above the lowest head), when
    there are some; else Blender's front, -Y."""
    import numpy as np

    floor = min(float(position[n][2]) for n in names)
    near_floor = floor + 0.1 * max(low - floor, 1e-9)
    steps = [position[child] - position[name] for name in names for child in children[name]
             if not children[child] and position[child][2] <= near_floor]
    if steps:
        mean = np.mean(steps, axis=0) * np.array([1.0, 1.0, 0.0])
        if np.linalg.norm(mean) > 1e-9:
            return mean / np.linalg.norm(mean)
    return np.array([0.0, -1.0, 0.0])
