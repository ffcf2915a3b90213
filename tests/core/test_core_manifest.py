"""The target-shape manifest (JSON, format 1): parsing and complete checking."""
import copy
import gzip
import json
import math
import os

import numpy as np
import pytest

from kimono_addon.core import manifest as mf
from kimono_addon.core import quaternion as qn
from kimono_addon.core.manifest import ManifestError

EXAMPLE = {
    "format": 1,
    "joints": {"ShoulderRight": {"bone": "RightArm", "threshold": 0.05, "region": "ShoulderRight"}},
    "targets": [
        {
            "name": "ShoulderRight_45",
            "joint": "ShoulderRight",
            "rotation": {"quaternion": [0.92, 0.0, 0.0, 0.38]},
            "shape": "targets/ShoulderRight_45.obj.gz",
            "space": "posed",
        }
    ],
}


def full_example():
    data = copy.deepcopy(EXAMPLE)
    data["joints"]["ElbowRight"] = {"bone": "RightForeArm"}
    data["obj_up"] = "Z"
    data["obj_scale"] = 0.01
    data["mode"] = "smooth"
    data["fallback"] = "rest"
    data["targets"] += [
        {
            "name": "ElbowRight_90",
            "joint": "ElbowRight",
            "rotation": {"euler_deg": [90, 0, 0], "order": "XYZ"},
            "shape": {"object": "Kimono_Elbow90"},
            "space": "rest",
            "pose": {"RightArm": {"quaternion": [1, 0, 0, 0]}, "RightForeArm": {"euler_deg": [90, 0, 0]}},
        },
        {
            "name": "ShoulderRight_euler",
            "joint": "ShoulderRight",
            "rotation": {"euler_deg": [10, 20, 30], "order": "ZYX"},
            "shape": "../shared/ShoulderRight_euler.obj",
        },
    ]
    return data


@pytest.fixture
def write(tmp_path):
    """Write a manifest (a dict, or raw text) into a garment folder; return its path."""

    def write(data, name="kimono_manifest.json"):
        folder = tmp_path / "garment"
        folder.mkdir(exist_ok=True)
        path = folder / name
        path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
        return str(path)

    return write


def test_example_manifest(write):
    path = write(EXAMPLE)
    loaded = mf.load(path)
    assert loaded.path == os.path.abspath(path)
    assert list(loaded.joints) == ["ShoulderRight"]
    joint = loaded.joints["ShoulderRight"]
    assert joint == mf.JointSpec("ShoulderRight", "RightArm", 0.05, "ShoulderRight")
    (target,) = loaded.targets
    assert target.name == "ShoulderRight_45" and target.joint == "ShoulderRight" and target.space == "posed"
    np.testing.assert_allclose(target.rotation, qn.as_unit([0.92, 0.0, 0.0, 0.38]))
    assert math.isclose(np.linalg.norm(target.rotation), 1.0)
    assert target.shape_file == os.path.join(os.path.dirname(os.path.abspath(path)), "targets", "ShoulderRight_45.obj.gz")
    assert target.shape_object == ""
    assert target.pose == {"RightArm": target.rotation}
    assert (loaded.obj_up, loaded.obj_scale, loaded.mode, loaded.fallback) == ("Y", 1.0, "", "")


def test_full_manifest(write):
    path = write(full_example())
    loaded = mf.load(path)
    assert list(loaded.joints) == ["ShoulderRight", "ElbowRight"]
    elbow = loaded.joints["ElbowRight"]
    assert elbow.threshold == 0.05 and elbow.region == "" and elbow.bone == "RightForeArm" and elbow.power == 2.0
    assert (loaded.obj_up, loaded.obj_scale, loaded.mode, loaded.fallback) == ("Z", 0.01, "smooth", "rest")
    elbow90 = loaded.targets[1]
    np.testing.assert_allclose(elbow90.rotation, [math.sqrt(0.5), math.sqrt(0.5), 0, 0], atol=1e-15)
    assert elbow90.shape_file == "" and elbow90.shape_object == "Kimono_Elbow90" and elbow90.space == "rest"
    assert set(elbow90.pose) == {"RightArm", "RightForeArm"}
    np.testing.assert_allclose(elbow90.pose["RightArm"], [1, 0, 0, 0])
    euler = loaded.targets[2]
    # 'ZYX': Z first, then Y, then X -> matrix Rx @ Ry @ Rz
    expected = qn.multiply(qn.from_axis_angle([1, 0, 0], math.radians(10)),
                           qn.multiply(qn.from_axis_angle([0, 1, 0], math.radians(20)),
                                       qn.from_axis_angle([0, 0, 1], math.radians(30))))
    np.testing.assert_allclose(euler.rotation, expected, atol=1e-12)
    garment = os.path.dirname(os.path.abspath(path))
    assert euler.shape_file == os.path.normpath(os.path.join(garment, "..", "shared", "ShoulderRight_euler.obj"))
    assert euler.space == "posed"  # the default


def test_relative_path_is_resolved_from_the_manifest_not_the_working_directory(write, tmp_path, monkeypatch):
    path = write(EXAMPLE)
    monkeypatch.chdir(tmp_path)
    loaded = mf.load(os.path.relpath(path))
    assert loaded.targets[0].shape_file == str(tmp_path / "garment" / "targets" / "ShoulderRight_45.obj.gz")


def test_euler_default_order_and_matrix():
    rotation = mf.parse_rotation({"euler_deg": [30, -45, 60]}, "where")
    x, y, z = np.radians([30, -45, 60])
    def axis(a, r):
        return qn.to_matrix(qn.from_axis_angle(a, r))
    np.testing.assert_allclose(qn.to_matrix(rotation), axis([0, 0, 1], z) @ axis([0, 1, 0], y) @ axis([1, 0, 0], x), atol=1e-12)


def with_target(**changes):
    data = copy.deepcopy(EXAMPLE)
    for key, value in changes.items():
        if value is None:
            del data["targets"][0][key]
        else:
            data["targets"][0][key] = value
    return data


def with_joint(name="ShoulderRight", **changes):
    data = copy.deepcopy(EXAMPLE)
    spec = data["joints"].pop("ShoulderRight")
    spec.update(changes)
    data["joints"][name] = spec
    data["targets"][0]["joint"] = name
    return data


def duplicate_target():
    data = copy.deepcopy(EXAMPLE)
    data["targets"].append(copy.deepcopy(data["targets"][0]))
    return data


BAD_TARGETS = [
    # (manifest, words the message must contain)
    (with_target(joint="ShoulderLeft"), ["ShoulderRight_45", "ShoulderLeft"]),
    (with_target(joint=None), ["ShoulderRight_45", "None"]),
    (with_target(rotation={"quaternion": [0, 0, 0, 0]}), ["ShoulderRight_45", "zero length", "0"]),
    (with_target(rotation={"quaternion": [1, 0, 0]}), ["ShoulderRight_45", "4 numbers", "[1, 0, 0]"]),
    (with_target(rotation={"quaternion": [1, 0, "0", 0]}), ["ShoulderRight_45", "'0'"]),
    (with_target(rotation={"quaternion": [1, 0, True, 0]}), ["ShoulderRight_45", "True"]),
    (with_target(rotation={"quaternion": [1, 0, float("nan"), 0]}), ["ShoulderRight_45", "not finite", "nan"]),
    (with_target(rotation={"quaternion": [1, 0, float("inf"), 0]}), ["ShoulderRight_45", "not finite", "inf"]),
    (with_target(rotation={"euler_deg": [10, 20, 30], "order": "XYX"}), ["ShoulderRight_45", "'XYX'"]),
    (with_target(rotation={"euler_deg": [10, 20, 30], "order": 123}), ["ShoulderRight_45", "123"]),
    (with_target(rotation={"euler_deg": [10, 20]}), ["ShoulderRight_45", "euler_deg", "[10, 20]"]),
    (with_target(rotation={"axis_angle": [1, 0, 0, 0]}), ["ShoulderRight_45", "axis_angle"]),
    (with_target(rotation=[1, 0, 0, 0]), ["ShoulderRight_45", "[1, 0, 0, 0]"]),
    (with_target(rotation=None), ["ShoulderRight_45", "None"]),
    (with_target(shape=None), ["ShoulderRight_45", "shape", "None"]),
    (with_target(shape=""), ["ShoulderRight_45", "shape", "''"]),
    (with_target(shape={"object": ""}), ["ShoulderRight_45", "shape"]),
    (with_target(shape=12), ["ShoulderRight_45", "shape", "12"]),
    (with_target(space="world"), ["ShoulderRight_45", "space", "'world'"]),
    (with_target(name="Basis"), ["'Basis'"]),
    (with_target(name=""), ["target #1", "name"]),
    (with_target(name=None), ["target #1", "name", "None"]),
    (duplicate_target(), ["ShoulderRight_45", "twice"]),
    (with_target(pose={"RightArm": {"quaternion": [0.5, 0.5, 0.5, 0.5]}}), ["ShoulderRight_45", "RightArm", "0.5"]),
    (with_target(pose={"RightHand": {"quaternion": [0, 0, 0, 0]}}), ["ShoulderRight_45", "RightHand", "zero length"]),
    (with_target(pose=[1, 0, 0, 0]), ["ShoulderRight_45", "pose", "[1, 0, 0, 0]"]),
]


@pytest.mark.parametrize("data, words", BAD_TARGETS, ids=[f"target-{i}" for i in range(len(BAD_TARGETS))])
def test_bad_targets(write, data, words):
    path = write(data)
    with pytest.raises(ManifestError) as caught:
        mf.load(path)
    message = str(caught.value)
    assert message.startswith(os.path.abspath(path) + ": ")
    for word in words:
        assert word in message, (word, message)


BAD_JOINTS = [
    (with_joint("RightShoulder"), ["'RightShoulder'", "Kinect"]),
    (with_joint("shoulderright"), ["'shoulderright'"]),
    (with_joint(threshold=0), ["ShoulderRight", "threshold", "0"]),
    (with_joint(threshold=-0.1), ["ShoulderRight", "threshold", "-0.1"]),
    (with_joint(threshold="0.05"), ["ShoulderRight", "threshold", "'0.05'"]),
    (with_joint(threshold=float("nan")), ["ShoulderRight", "threshold", "nan"]),
    (with_joint(threshold=float("inf")), ["ShoulderRight", "threshold", "inf"]),
    (with_joint(threshold=True), ["ShoulderRight", "threshold", "True"]),
    (with_joint(power=0), ["ShoulderRight", "power", "0"]),
    (with_joint(power="0.5"), ["ShoulderRight", "power", "'0.5'"]),
    (with_joint(distance="swing"), ["ShoulderRight", "distance", "'swing'", "swing_twist"]),
    (with_joint(distance=["swing_twist"]), ["ShoulderRight", "distance"]),
    (with_joint(twist_weight=-1), ["ShoulderRight", "twist_weight", "-1"]),
    (with_joint(twist_weight="0.5"), ["ShoulderRight", "twist_weight", "'0.5'"]),
    (with_joint(twist_weight=float("inf")), ["ShoulderRight", "twist_weight", "inf"]),
    (with_joint(bone=""), ["ShoulderRight", "bone", "''"]),
    (with_joint(bone=None), ["ShoulderRight", "bone", "None"]),
    (with_joint(region=3), ["ShoulderRight", "region", "3"]),
]


@pytest.mark.parametrize("data, words", BAD_JOINTS, ids=[f"joint-{i}" for i in range(len(BAD_JOINTS))])
def test_bad_joints(write, data, words):
    path = write(data)
    with pytest.raises(ManifestError) as caught:
        mf.load(path)
    message = str(caught.value)
    assert message.startswith(os.path.abspath(path) + ": ")
    for word in words:
        assert word in message, (word, message)


def top(**changes):
    data = copy.deepcopy(EXAMPLE)
    for key, value in changes.items():
        if value is None:
            del data[key]
        else:
            data[key] = value
    return data


def nested(value, depth):
    for _ in range(depth):
        value = [value]
    return value


BAD_FILES = [
    ("{not json", ["not valid JSON", "line 1"]),
    ('{"format": 1,\n "joints": {}\n', ["not valid JSON", "line 3"]),
    (top(format=True), ["'format'", "True"]),
    ("[1, 2]", ["JSON object"]),
    (top(format=2), ["'format'", "2"]),
    (top(format="1"), ["'format'", "'1'"]),
    (top(format=None), ["'format'", "None"]),
    (top(joints={}), ["'joints'"]),
    (top(joints=["ShoulderRight"]), ["'joints'"]),
    (top(targets=[]), ["'targets'"]),
    (top(targets={"a": 1}), ["'targets'"]),
    (top(targets=[3]), ["target #1", "3"]),
    (top(obj_up="X"), ["obj_up", "'X'"]),
    (top(obj_scale=0), ["obj_scale", "0"]),
    (top(obj_scale="1"), ["obj_scale", "'1'"]),
    (top(mode="fast"), ["mode", "'fast'"]),
    (top(fallback="zero"), ["fallback", "'zero'"]),
    (top(format=1.0), ["'format'", "1.0"]),
    ('{"a": ' * 100_000 + "1" + "}" * 100_000, ["nested 100000 deep", "at most 32"]),
    ("[" * 100_000, ["nested 100000 deep"]),
    (top(obj_up=nested("Y", 32)), ["nested 33 deep"]),
    (top(targets=[dict(EXAMPLE["targets"][0], shape="targets/S\ud800.obj")]), ["not valid text", "lone surrogate"]),
    (top(targets=[dict(EXAMPLE["targets"][0], name="S\udc80")]), ["not valid text", '"S\\udc80"']),
    (top(targets=[dict(EXAMPLE["targets"][0], pose={"Spine\ud800": {"quaternion": [1, 0, 0, 0]}})]),
     ["not valid text", "Spine"]),
    ('{"format": 1, "obj_scale": ' + "1" * 5000 + "}", ["not a manifest", "4300 digits"]),
]


@pytest.mark.parametrize("data, words", BAD_FILES, ids=[f"file-{i}" for i in range(len(BAD_FILES))])
def test_bad_files(write, data, words):
    path = write(data)
    with pytest.raises(ManifestError) as caught:
        mf.load(path)
    message = str(caught.value)
    assert message.startswith(os.path.abspath(path) + ": ")
    for word in words:
        assert word in message, (word, message)


def test_nan_literal_in_the_json_text(write):
    text = json.dumps(EXAMPLE).replace("[0.92, 0.0, 0.0, 0.38]", "[NaN, 0.0, 0.0, 0.38]")
    with pytest.raises(ManifestError, match="ShoulderRight_45.*not finite"):
        mf.load(write(text))


def test_a_joint_listed_twice(write):
    text = json.dumps(EXAMPLE).replace(
        '"joints": {', '"joints": {"ShoulderRight": {"bone": "LeftArm", "threshold": 0.1}, '
    )
    assert text.count('"ShoulderRight": {') == 2
    with pytest.raises(ManifestError, match="'ShoulderRight' appears twice"):
        mf.load(write(text))


def test_a_bone_posed_twice(write):
    text = json.dumps(with_target(pose={"Spine": {"quaternion": [1, 0, 0, 0]}})).replace(
        '"pose": {', '"pose": {"Spine": {"quaternion": [0, 1, 0, 0]}, '
    )
    with pytest.raises(ManifestError, match="'Spine' appears twice"):
        mf.load(write(text))


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ManifestError, match="nowhere.json: manifest file not found"):
        mf.load(tmp_path / "nowhere.json")
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ManifestError, match="binary.json: cannot be read"):
        mf.load(binary)


def test_consistent_pose_is_accepted_and_sign_does_not_matter(write):
    data = with_target(pose={"RightArm": {"quaternion": [-0.92, 0.0, 0.0, -0.38]}, "Spine": {"euler_deg": [0, 5, 0]}})
    target = mf.load(write(data)).targets[0]
    np.testing.assert_allclose(target.pose["RightArm"], qn.as_unit([0.92, 0, 0, 0.38]))
    assert set(target.pose) == {"RightArm", "Spine"}


def test_parse_without_a_file():
    loaded = mf.parse(copy.deepcopy(EXAMPLE), "/garment/kimono_manifest.json")
    assert loaded.targets[0].shape_file == os.path.normpath("/garment/targets/ShoulderRight_45.obj.gz")
    with pytest.raises(ManifestError, match="^memory: "):
        mf.parse({"format": 1}, "memory")


def test_manifest_error_is_a_value_error():
    assert issubclass(ManifestError, ValueError)


def test_mode_fitted_and_a_joints_power(write):
    data = full_example()
    data["mode"] = "fitted"
    data["joints"]["ElbowRight"]["power"] = 0.5
    loaded = mf.load(write(data))
    assert loaded.mode == "fitted" and loaded.joints["ElbowRight"].power == 0.5


def test_a_joints_distance(write):
    data = full_example()
    data["joints"]["ElbowRight"].update(distance="swing_twist", twist_weight=0.1)
    loaded = mf.load(write(data))
    assert loaded.joints["ElbowRight"].distance == "swing_twist" and loaded.joints["ElbowRight"].twist_weight == 0.1
    assert loaded.joints["ShoulderRight"].distance == "rotation"  # the paper's D unless asked


def test_region_weights_are_a_file_beside_the_manifest(write, tmp_path):
    data = copy.deepcopy(EXAMPLE)
    data["joints"]["ShoulderRight"]["region_weights"] = "regions/ShoulderRight.txt.gz"
    manifest = mf.parse(data, str(tmp_path / "m.json"))
    path = manifest.joints["ShoulderRight"].region_weights
    assert path == os.path.join(str(tmp_path), "regions", "ShoulderRight.txt.gz")
    os.makedirs(os.path.dirname(path))
    with gzip.open(path, "wb") as handle:
        handle.write(b"0\n0.5\n1\n")
    assert mf.read_weights(path, 3).tolist() == [0.0, 0.5, 1.0]
    with pytest.raises(ManifestError, match="3 region weights, the garment has 4 vertices"):
        mf.read_weights(path, 4)
    with gzip.open(path, "wb") as handle:
        handle.write(b"0\n1.5\nnan\n")
    with pytest.raises(ManifestError, match="finite numbers from 0 to 1"):
        mf.read_weights(path, 3)
    with pytest.raises(ManifestError, match="file not found"):
        mf.read_weights(path + ".missing", 3)
