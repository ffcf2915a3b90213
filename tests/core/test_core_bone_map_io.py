"""Bone map files: written and read back, and every bad one refused with one line."""
import pytest

from kimono_addon.core import bone_map_io as io
from kimono_addon.core.bone_map_io import BoneMapError

MAP = {"LeftCollar": "LeftShoulder", "LeftShoulder": "LeftArm", "LeftElbow": "LeftForeArm", "RightShoulder": "RightArm",
       "RightElbow": "RightForeArm"}


def test_round_trip():
    assert io.parse(io.format_map(MAP, "BIOVISION", "CMU")) == (MAP, "BIOVISION", "CMU")
    # a pair of surrogates is one character (an emoji): text, not a lone surrogate
    assert io.parse('{"bones": {"a\\ud83d\\ude00": "b"}}')[0] == {"a\U0001f600": "b"}
    assert io.parse('{"bones": {"a": "' + "[" * 40 + '"}}')[0] == {"a": "[" * 40}  # brackets in a name are not nesting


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
    ("{", "not valid JSON"),
    ("[]", "JSON object"),
    ('{"format": 2, "bones": {"a": "b"}}', "format 2"),
    ('{"bones": []}', "non-empty object"),
    ('{"bones": {"a": 3}}', "both must be bone names"),
    ('{"bones": {"a": ""}}', "both must be bone names"),
    ('{"bones": {"a": "x", "b": "x"}}', "target bone 'x' is mapped twice"),
    ('{"bones": {"a": "' + "x" * 80 + '"}}', "bytes long"),
    ('{"bones": {"a": "b"}, "source_preset": 7}', "source_preset must be text"),
    ('{"bones": {"RightArm": "a", "RightArm": "b"}}', "'RightArm' appears twice"),
    ('{"format": 1, "format": 1, "bones": {"a": "b"}}', "'format' appears twice"),
    ('{"format": true, "bones": {"a": "b"}}', "format True is not one"),
    ('{"format": 1.0, "bones": {"a": "b"}}', "format 1.0 is not one"),
    ('{"format": "1", "bones": {"a": "b"}}', "format '1' is not one"),
    ('{"format": ' + "1" * 5000 + ', "bones": {"a": "b"}}', "4300 digits"),
    ('{"a": ' * 200_000 + "1" + "}" * 200_000, "nested 200000 deep"),
    ("[" * 200_000, "nested 200000 deep"),
    ('{"bones": {"a": ' + "[" * 33 + "]" * 33 + "}}", "nested 35 deep"),
    ('{"bones": {"a\\ud800": "b"}}', "bone 'a\\ud800' is not valid text"),
    ('{"bones": {"a": "b\\udfff"}}', "bone 'b\\udfff' is not valid text"),
    ('{"bones": {"a": "b"}, "target_preset": "\\ud83d"}', "target_preset '\\ud83d' is not valid text"),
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
