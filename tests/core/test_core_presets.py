"""Skeleton presets detected from bone names, and bone maps between two skeletons."""
import pytest

from kimono_addon.core import presets

CMU = ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RHipJoint", "RightUpLeg",
       "RightLeg", "RightFoot", "RightToeBase", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head",
       "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand"]
MIXAMO = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
          "RightShoulder", "RightArm", "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
          "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]
RIGIFY = ["spine", "spine.001", "spine.002", "spine.003", "spine.004", "spine.005", "spine.006", "shoulder.L",
          "upper_arm.L", "forearm.L", "hand.L", "shoulder.R", "upper_arm.R", "forearm.R", "hand.R",
          "thigh.L", "shin.L", "foot.L", "toe.L", "thigh.R", "shin.R", "foot.R", "toe.R"]
KINECT = ["SpineBase", "SpineMid", "Neck", "Head", "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
          "ShoulderRight", "ElbowRight", "WristRight", "HandRight", "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
          "HipRight", "KneeRight", "AnkleRight", "FootRight", "SpineShoulder"]
MAKEHUMAN = ["root", "spine05", "spine04", "spine03", "spine02", "spine01", "neck01", "neck02", "head",
             "clavicle.L", "shoulder01.L", "upperarm01.L", "upperarm02.L", "lowerarm01.L", "lowerarm02.L", "wrist.L",
             "clavicle.R", "shoulder01.R", "upperarm01.R", "upperarm02.R", "lowerarm01.R", "lowerarm02.R", "wrist.R",
             "upperleg01.L", "lowerleg01.L", "foot.L", "upperleg01.R", "lowerleg01.R", "foot.R"]


@pytest.mark.parametrize("names, preset, upper_arm_left", [
    (CMU, "CMU", "LeftArm"),
    (MIXAMO, "MIXAMO", "LeftArm"),
    (["mixamorig:" + n for n in MIXAMO], "MIXAMO", "mixamorig:LeftArm"),
    (["mixamorig1:" + n for n in MIXAMO], "MIXAMO", "mixamorig1:LeftArm"),
    (RIGIFY, "RIGIFY", "upper_arm.L"),
    (["DEF-" + n for n in RIGIFY], "RIGIFY", "DEF-upper_arm.L"),
    (["ORG-" + n for n in RIGIFY] + ["upper_arm_fk.L"], "RIGIFY", "ORG-upper_arm.L"),
    (KINECT, "KINECT", "ShoulderLeft"),
    (MAKEHUMAN, "MAKEHUMAN", "upperarm01.L"),
])
def test_presets_are_detected_from_bone_names(names, preset, upper_arm_left):
    found = presets.detect(names)
    assert found.preset == preset, found.message
    assert found.bones["ShoulderLeft"] == upper_arm_left
    assert found.bones["ElbowRight"] in names


def test_full_cmu_skeleton_is_cmu_not_mixamo_and_finds_everything():
    found = presets.detect(CMU)
    assert found.preset == "CMU" and found.missing == []


def test_unknown_skeleton_is_refused_listing_the_bones_not_found():
    found = presets.detect(["Root", "Torso", "arm_l", "LeftArm", "LeftForeArm"])
    assert found.preset == ""
    assert "unknown skeleton" in found.message
    assert "RightArm" in found.message and "RightForeArm" in found.message
    with pytest.raises(ValueError, match="RightForeArm"):
        presets.bone_map(["Root", "LeftArm", "LeftForeArm"], CMU)


def test_a_named_preset_that_does_not_fit_says_so():
    found = presets.detect(CMU, "RIGIFY")
    assert found.preset == "" and "upper_arm.L" in found.message


def test_bone_map_pairs_the_roles_of_both_skeletons():
    mapping, source, target = presets.bone_map(["DEF-" + n for n in RIGIFY], CMU)
    assert mapping["DEF-upper_arm.R"] == "RightArm"
    assert mapping["DEF-forearm.L"] == "LeftForeArm"
    assert mapping["DEF-shoulder.L"] == "LeftShoulder"
    assert mapping["DEF-spine"] == "Hips"
    assert len(set(mapping.values())) == len(mapping)
    mapping, _, _ = presets.bone_map(KINECT, CMU)
    assert mapping["ShoulderRight"] == "RightArm" and "LeftShoulder" not in mapping.values()


def test_left_and_right_are_never_swapped_in_any_preset():
    for preset in presets.PRESETS.values():
        for role, bone in preset.roles.items():
            if role.endswith("Left"):
                assert "Right" not in bone and not bone.endswith(".R"), (preset.name, role, bone)
            if role.endswith("Right"):
                assert "Left" not in bone and not bone.endswith(".L"), (preset.name, role, bone)
