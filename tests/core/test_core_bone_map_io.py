"""Bone map files: written and read back, and every bad one refused with one line."""
import pytest

from kimono_addon.core import bone_map_io as io
from kimono_addon.core.bone_map_io import BoneMapError

MAP = {"LeftCollar": "LeftShoulder", "LeftShoulder": "LeftArm", "LeftElbow": "LeftForeArm", "RightShoulder": "RightArm",
       "RightElbow": "RightForeArm"}


def test_round_trip():
    assert io.parse(io.format_map(MAP, "BIOVISION", "CMU")) == (MAP, "BIOVISION", "CMU")


def test_read_a_file(tmp_path):
    path = tmp_path / "map.json"
    path.write_text(io.format_map(MAP))
    assert io.read(str(path))[0] == MAP
    with pytest.raises(BoneMapError, match="absent.json"):
        io.read(str(tmp_path / "absent.json"))
    (tmp_path / "binary.json").write_bytes(b"\0\1\2")
    with pytest.raises(BoneMapError, match="binary"):
        io.read(str(tmp_path / "binary.json"))


@pytest.mark.parametrize("text, words", [
    ("{", "not JSON"),
    ("[]", "JSON object"),
    ('{"format": 2, "bones": {"a": "b"}}', "format 2"),
    ('{"bones": []}', "non-empty object"),
    ('{"bones": {"a": 3}}', "both must be bone names"),
    ('{"bones": {"a": ""}}', "both must be bone names"),
    ('{"bones": {"a": "x", "b": "x"}}', "target bone 'x' is mapped twice"),
    ('{"bones": {"a": "' + "x" * 80 + '"}}', "bytes long"),
    ('{"bones": {"a": "b"}, "source_preset": 7}', "source_preset must be text"),
])
def test_bad_maps(text, words):
    with pytest.raises(BoneMapError, match="my.json") as caught:
        io.parse(text, "my.json")
    assert words in str(caught.value)
    assert "\n" not in str(caught.value)


def test_check_against_both_skeletons_and_the_driving_bones():
    source = set(MAP) | {"Hips"}
    target = set(MAP.values()) | {"Hips"}
    io.check(MAP, source, target, ["LeftArm", "RightArm", "LeftForeArm", "RightForeArm"])
    with pytest.raises(BoneMapError, match="source bone 'LeftCollar' is not in"):
        io.check(MAP, source - {"LeftCollar"}, target, [])
    with pytest.raises(BoneMapError, match="target bone 'LeftArm' is not in"):
        io.check(MAP, source, target - {"LeftArm"}, [])
    with pytest.raises(BoneMapError, match="nothing drives 'LeftHand'"):
        io.check(MAP, source, target, ["LeftArm", "LeftHand"])
