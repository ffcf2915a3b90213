"""Skeleton conventions decided by the hierarchy, not by the names alone, and humanoid arms
found from the hierarchy when no preset fits."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import presets

# A humanoid by role: parent role and rest head (T pose, facing -Y, left = +X, Z up).
BODY = {
    "SpineBase": (None, (0, 0, 1.0)), "SpineMid": ("SpineBase", (0, 0, 1.2)),
    "SpineShoulder": ("SpineMid", (0, 0, 1.4)), "Neck": ("SpineShoulder", (0, 0, 1.55)), "Head": ("Neck", (0, 0, 1.65)),
}
for _side, _x in (("Left", 1.0), ("Right", -1.0)):
    BODY.update({
        f"Clavicle{_side}": ("SpineShoulder", (0.03 * _x, 0, 1.45)),
        f"Shoulder{_side}": (f"Clavicle{_side}", (0.18 * _x, 0, 1.45)),
        f"Elbow{_side}": (f"Shoulder{_side}", (0.45 * _x, 0, 1.45)), f"Wrist{_side}": (f"Elbow{_side}", (0.7 * _x, 0, 1.45)),
        f"Hip{_side}": ("SpineBase", (0.1 * _x, 0, 0.95)), f"Knee{_side}": (f"Hip{_side}", (0.1 * _x, 0, 0.5)),
        f"Ankle{_side}": (f"Knee{_side}", (0.1 * _x, 0, 0.08)), f"Foot{_side}": (f"Ankle{_side}", (0.1 * _x, -0.12, 0.02)),
    })
FINGERS = {"Index": (0.8, -0.02), "Thumb": (0.76, -0.05)}


def skeleton(preset_name, prefix=""):
    """Bone names, parents and heads of a humanoid named by ``preset_name`` (roles it lacks are
    left out, their children hung on the role above), with two finger bones on each hand and,
    for Daz, its twist bones."""
    preset = presets.PRESETS[preset_name]
    names, parents, heads = [], {}, {}

    def bone_of(role):
        while role is not None and role not in preset.roles:
            role = BODY[role][0]
        return None if role is None else prefix + preset.roles[role]

    for role, (parent, head) in BODY.items():
        if role not in preset.roles:
            continue
        name = prefix + preset.roles[role]
        names.append(name)
        parents[name], heads[name] = bone_of(parent), np.array(head, dtype=float)
    for role, twist in preset.source_roles.items():  # Daz: bend > twist > next bend
        bend = prefix + preset.roles[role]
        child = next(n for n in names if parents[n] == bend)
        names.append(prefix + twist)
        parents[prefix + twist], parents[child] = bend, prefix + twist
        heads[prefix + twist] = (heads[bend] + heads[child]) / 2
    for side, x in (("Left", 1.0), ("Right", -1.0)):
        hand = bone_of(f"Wrist{side}")
        for finger, (along, front) in FINGERS.items():
            name = f"{hand}_{finger}"
            names.append(name)
            parents[name], heads[name] = hand, np.array([along * x, front, 1.45])
    return names, parents, heads


CONVENTIONS = ["CMU", "MIXAMO", "RIGIFY", "MAKEHUMAN", "KINECT", "BIOVISION", "BIPED", "UNREAL", "VRM", "VROID", "SMPL",
               "DAZ"]


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_each_convention_is_found_with_its_hierarchy(convention):
    prefix = presets.PRESETS[convention].prefixes[0]
    names, parents, heads = skeleton(convention, prefix)
    found = presets.detect(names, parents=parents, heads=heads)
    assert found.preset == convention, found.message
    roles = presets.PRESETS[convention].roles
    for role in presets.ARM_ROLES:
        assert found.bones[role] == prefix + roles[role]


def test_left_shoulder_is_the_clavicle_in_cmu_and_the_upper_arm_in_biovision():
    (cmu_names, cmu_parents, _), (bvh_names, bvh_parents, _) = skeleton("CMU"), skeleton("BIOVISION")
    cmu, biovision = presets.detect(cmu_names, parents=cmu_parents), presets.detect(bvh_names, parents=bvh_parents)
    assert cmu.bones["ClavicleLeft"] == "LeftShoulder" and cmu.bones["ShoulderLeft"] == "LeftArm"
    assert biovision.bones["ShoulderLeft"] == "LeftShoulder" and biovision.bones["ElbowLeft"] == "LeftElbow"


def test_names_that_do_not_chain_are_refused():
    names, parents, heads = skeleton("CMU")
    parents = dict(parents, LeftForeArm="LeftShoulder", LeftArm="LeftForeArm")  # forearm above the upper arm
    found = presets.detect(names, parents=parents)
    assert not found.preset and "do not chain from the body to the hand" in found.message, found.message
    assert presets.detect(names).preset == "CMU"  # by the names alone it would have passed


def test_vrm_names_match_whatever_their_case():
    names, parents, _ = skeleton("VRM")
    lower = [n[0].lower() + n[1:] for n in names]
    found = presets.detect(lower, parents={k[0].lower() + k[1:]: (v[0].lower() + v[1:] if v else None)
                                           for k, v in parents.items()})
    assert found.preset == "VRM" and found.bones["ShoulderLeft"] == "leftUpperArm"


def test_a_daz_clip_is_read_at_its_twist_bones():
    source, source_parents, _ = skeleton("DAZ")
    target, target_parents, _ = skeleton("CMU")
    mapping, _, _ = presets.bone_map(source, target, source_parents=source_parents, target_parents=target_parents)
    assert mapping["lShldrTwist"] == "LeftArm" and mapping["lForearmTwist"] == "LeftForeArm"
    assert mapping["lCollar"] == "LeftShoulder" and "lShldrBend" not in mapping


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), facing_plus_y=st.booleans())
def test_arms_of_a_skeleton_with_random_names_are_found_from_its_structure(seed, facing_plus_y):
    names, parents, heads = skeleton("CMU")
    rng = np.random.default_rng(seed)
    rename = {n: f"b{i:03d}_{rng.integers(1e6)}" for i, n in enumerate(rng.permutation(names))}
    turn = np.diag([-1.0, -1.0, 1.0]) if facing_plus_y else np.eye(3)  # turned half round: its left is -X
    found = presets.detect([rename[n] for n in names], parents={rename[k]: rename.get(v) for k, v in parents.items()},
                           heads={rename[k]: turn @ v for k, v in heads.items()})
    assert found.preset == presets.STRUCTURE, found.message
    for role, bone in (("ClavicleLeft", "LeftShoulder"), ("ShoulderLeft", "LeftArm"), ("ElbowLeft", "LeftForeArm"),
                       ("WristLeft", "LeftHand"), ("ShoulderRight", "RightArm"), ("ElbowRight", "RightForeArm")):
        assert found.bones[role] == rename[bone], role


def test_a_skeleton_without_arms_is_refused_naming_the_way_out():
    names = ["root", "spine", "neck", "head"]
    parents = {"root": None, "spine": "root", "neck": "spine", "head": "neck"}
    heads = {"root": (0, 0, 1), "spine": (0, 0, 1.2), "neck": (0, 0, 1.5), "head": (0, 0, 1.6)}
    found = presets.detect(names, parents=parents, heads=heads)
    assert not found.preset and "no preset finds both arms" in found.message
