"""Joint regions from skin weights, mirror vertex correspondence, and side-swapped names."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kimono_addon.core import joints, regions, symmetry

# A Mixamo-like right arm plus a spine and a left arm: bone -> parent.
PARENTS = {
    "Hips": None,
    "Spine": "Hips",
    "RightShoulder": "Spine",
    "RightArm": "RightShoulder",
    "RightForeArm": "RightArm",
    "RightHand": "RightForeArm",
    "LeftShoulder": "Spine",
    "LeftArm": "LeftShoulder",
    "LeftForeArm": "LeftArm",
}
BONES = ["Spine", "RightArm", "RightForeArm", "RightHand", "LeftArm", "LeftForeArm"]
JOINT_BONES = {"ShoulderRight": "RightArm", "ElbowRight": "RightForeArm", "ShoulderLeft": "LeftArm"}


def test_descendants():
    assert sorted(regions.descendants("RightArm", PARENTS)) == ["RightArm", "RightForeArm", "RightHand"]
    assert regions.descendants("RightHand", PARENTS) == ["RightHand"]
    assert sorted(regions.descendants("Spine", PARENTS)) == sorted(set(PARENTS) - {"Hips"})
    assert regions.descendants("NotABone", PARENTS) == ["NotABone"]


def test_nested_shoulder_and_elbow_regions():
    weights = np.array([
        # Spine, RArm, RFore, RHand, LArm, LFore
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # torso only: in no region
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],  # upper arm: the shoulder's
        [0.5, 0.5, 0.0, 0.0, 0.0, 0.0],  # half torso: half the shoulder's
        [0.0, 0.5, 0.5, 0.0, 0.0, 0.0],  # around the elbow: both, scaled to sum 1
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0],  # hand (unnormalised weight): both nested regions
        [0.0, 0.0, 0.0, 0.0, 0.3, 0.1],  # left arm
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # no weights at all
    ])
    result = regions.generate_regions(weights, BONES, JOINT_BONES, PARENTS)
    assert set(result) == set(JOINT_BONES)
    np.testing.assert_allclose(result["ShoulderRight"], [0, 1, 0.5, 1 / 1.5, 0.5, 0, 0])
    np.testing.assert_allclose(result["ElbowRight"], [0, 0, 0, 0.5 / 1.5, 0.5, 0, 0])
    np.testing.assert_allclose(result["ShoulderLeft"], [0, 0, 0, 0, 0, 1, 0])
    total = sum(result.values())
    assert np.all(total <= 1.0 + 1e-12)


def test_unrelated_bones_and_missing_columns_give_zero():
    weights = np.array([[1.0, 0.0], [0.2, 0.8]])
    result = regions.generate_regions(weights, ["Spine", "Head"], {"ShoulderRight": "RightArm"}, PARENTS)
    np.testing.assert_array_equal(result["ShoulderRight"], [0.0, 0.0])
    result = regions.generate_regions(weights, ["Spine", "Head"], {"ElbowLeft": "NoSuchBone"}, PARENTS)
    np.testing.assert_array_equal(result["ElbowLeft"], [0.0, 0.0])


def test_no_joints():
    assert regions.generate_regions(np.ones((3, 2)), ["Spine", "RightArm"], {}, PARENTS) == {}


@settings(max_examples=60)
@given(st.integers(min_value=0, max_value=2**32 - 1), st.integers(min_value=1, max_value=30))
def test_regions_are_weights_summing_to_at_most_one(seed, count):
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0, 1, size=(count, len(BONES))) * (rng.random(size=(count, len(BONES))) < 0.5)
    joint_bones = dict(JOINT_BONES, ElbowLeft="LeftForeArm")
    result = regions.generate_regions(weights, BONES, joint_bones, PARENTS)
    stacked = np.array(list(result.values()))
    assert np.all(stacked >= 0.0) and np.all(stacked <= 1.0 + 1e-12)
    assert np.all(stacked.sum(axis=0) <= 1.0 + 1e-12)
    # a vertex with weight on no arm bone is in no region
    no_arm = weights[:, 1:].sum(axis=1) == 0
    assert np.all(stacked[:, no_arm] == 0.0)
    # scaling a vertex's weights does not change its regions (Blender normalises them)
    scaled = regions.generate_regions(weights * 7.5, BONES, joint_bones, PARENTS)
    for joint in result:
        np.testing.assert_allclose(scaled[joint], result[joint], atol=1e-12)


# --- mirror correspondence ----------------------------------------------------------------


def brute_force_mirror(positions, tolerance):
    mirrored = positions * [-1, 1, 1]
    d = np.linalg.norm(positions[None, :, :] - mirrored[:, None, :], axis=2)
    best = d.argmin(axis=1)
    return np.where(d.min(axis=1) <= tolerance, best, -1)


@settings(max_examples=60)
@given(st.integers(min_value=0, max_value=2**32 - 1), st.integers(min_value=1, max_value=60), st.booleans())
def test_symmetric_point_sets_map_to_their_partners(seed, half, with_centre):
    rng = np.random.default_rng(seed)
    side = rng.uniform(-1, 1, size=(half, 3))
    side[:, 0] = np.abs(side[:, 0]) + 0.01
    centre = rng.uniform(-1, 1, size=(3 if with_centre else 0, 3)) * [0, 1, 1]
    positions = np.concatenate([side, side * [-1, 1, 1], centre])
    # a little export noise, well below the tolerance
    positions += rng.normal(scale=1e-7, size=positions.shape)
    order = rng.permutation(len(positions))
    shuffled = positions[order]
    expected = np.concatenate([np.arange(half) + half, np.arange(half), np.arange(len(centre)) + 2 * half])
    # position i in 'shuffled' is original order[i]; its partner is expected[order[i]]
    where = np.argsort(order)
    indices, distances = symmetry.mirror_correspondence(shuffled, 1e-5)
    # points closer than the tolerance to one another would be ambiguous; the random sets are not
    np.testing.assert_array_equal(indices, where[expected[order]])
    assert np.all(distances <= 1e-5)
    np.testing.assert_array_equal(indices[indices], np.arange(len(shuffled)))  # an involution


def test_asymmetric_vertex_gives_minus_one():
    positions = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.5, 0.5, 0.5], [-0.5, 0.5, 0.5 + 1e-3], [0.0, 2.0, 0.0]])
    indices, distances = symmetry.mirror_correspondence(positions, 1e-4)
    np.testing.assert_array_equal(indices, [1, 0, -1, -1, 4])
    assert distances[2] > 1e-4 and distances[3] > 1e-4
    # with a looser tolerance the slightly-off pair matches
    indices, _ = symmetry.mirror_correspondence(positions, 2e-3)
    np.testing.assert_array_equal(indices, [1, 0, 3, 2, 4])


@settings(max_examples=30)
@given(st.integers(min_value=0, max_value=2**32 - 1), st.sampled_from([0.01, 0.05, 0.2]))
def test_mirror_correspondence_matches_brute_force(seed, tolerance):
    rng = np.random.default_rng(seed)
    side = rng.uniform(-1, 1, size=(40, 3))
    positions = np.concatenate([side, side * [-1, 1, 1] + rng.normal(scale=tolerance, size=side.shape)])
    indices, distances = symmetry.mirror_correspondence(positions, tolerance)
    expected = brute_force_mirror(positions, tolerance)
    mirrored = positions * [-1, 1, 1]
    found = indices >= 0
    np.testing.assert_array_equal(found, expected >= 0)
    # the nearest partner (ties aside: compare the distances rather than the indices)
    nearest = np.linalg.norm(positions[expected[found]] - mirrored[found], axis=1)
    np.testing.assert_allclose(distances[found], nearest, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(positions[indices[found]] - mirrored[found], axis=1), nearest, atol=1e-12)


def test_mirror_correspondence_far_from_the_origin_and_empty():
    positions = np.array([[1234.5, -800.25, 3000.0], [-1234.5, -800.25, 3000.0]])
    indices, _ = symmetry.mirror_correspondence(positions, 1e-4)
    np.testing.assert_array_equal(indices, [1, 0])
    indices, distances = symmetry.mirror_correspondence(np.zeros((0, 3)), 1e-4)
    assert indices.shape == (0,) and distances.shape == (0,)


# --- names ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, mirrored",
    [
        ("ShoulderLeft", "ShoulderRight"),
        ("ElbowRight", "ElbowLeft"),
        ("LeftArm", "RightArm"),
        ("mixamorig:RightForeArm", "mixamorig:LeftForeArm"),
        ("upper_arm.L", "upper_arm.R"),
        ("forearm.R", "forearm.L"),
        ("hand_L", "hand_R"),
        ("thigh.l", "thigh.r"),
        ("foot_r", "foot_l"),
        ("left_hand", "right_hand"),
        ("LEFT_EYE", "RIGHT_EYE"),
        ("SpineBase", "SpineBase"),
        ("Head", "Head"),
        ("Bright", "Bright"),  # side words inside other words are not sides
        ("Copyright_Left", "Copyright_Right"),
        ("upright.L", "upright.R"),
        ("BRIGHTNESS", "BRIGHTNESS"),
        ("", ""),
    ],
)
def test_mirror_name(name, mirrored):
    assert joints.mirror_name(name) == mirrored
    assert joints.mirror_name(mirrored) == name


@pytest.mark.parametrize("name", joints.KINECT_JOINTS)
def test_mirror_name_of_every_kinect_joint_is_a_kinect_joint(name):
    mirrored = joints.mirror_name(name)
    assert mirrored in joints.KINECT_JOINTS
    assert joints.mirror_name(mirrored) == name
    assert (mirrored == name) == ("Left" not in name and "Right" not in name)


stems = st.text(alphabet="abcdefghijkmnopqstuvwxyzABCDEFGHIJKMNOPQSTUVWXYZ0123456789:-", min_size=0, max_size=10)
sides = st.sampled_from(["Left", "Right", "left", "right", "LEFT", "RIGHT"])
suffixes = st.sampled_from([".L", ".R", "_L", "_R", ".l", ".r", "_l", "_r"])


separators = st.sampled_from(["_", ".", ":", "-", " "])


@given(stems, separators, sides, separators, stems)
def test_mirror_name_round_trips_side_words(before, left_of, side, right_of, after):
    name = before + left_of + side + right_of + after
    assert joints.mirror_name(name) != name
    assert joints.mirror_name(joints.mirror_name(name)) == name


@given(stems, suffixes)
def test_mirror_name_round_trips_side_suffixes(stem, suffix):
    name = stem + suffix
    assert joints.mirror_name(name) != name
    assert joints.mirror_name(joints.mirror_name(name)) == name


def test_default_joints_are_kinect_joints():
    assert set(joints.DEFAULT_JOINTS) <= set(joints.KINECT_JOINTS)
    assert len(set(joints.KINECT_JOINTS)) == 25
    assert joints.DEFAULT_THRESHOLD > 0


def test_core_imports_without_blender():
    """``kimono_addon`` and every ``core`` module import without bpy or mathutils."""
    import os
    import subprocess
    import sys

    repo_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

    code = (
        "import sys, kimono_addon, pkgutil, importlib, kimono_addon.core as core\n"
        "for m in pkgutil.iter_modules(core.__path__): importlib.import_module('kimono_addon.core.' + m.name)\n"
        "bad = sorted(n for n in sys.modules if n.split('.')[0] in ('bpy', 'mathutils', 'bmesh'))\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=repo_root, check=True)
