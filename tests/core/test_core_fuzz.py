"""Random mutations of valid inputs, and arbitrary text, against the readers of the manifest, OBJ
files, bone maps and BVH clips: every input is read or refused with the reader's own error
(never another exception), within bounded memory."""
import json
import tracemalloc

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kimono_addon.core import bone_map_io, bvh_motion, limits, obj_io
from kimono_addon.core import manifest as mf

MANIFEST = json.dumps({
    "format": 1, "obj_up": "Y", "obj_scale": 1.0, "mode": "paper", "fallback": "nearest",
    "joints": {"ShoulderRight": {"bone": "RightArm", "threshold": 0.05, "region": "ShoulderRight", "power": 2},
               "ElbowRight": {"bone": "RightForeArm"}},
    "targets": [{"name": "S45", "joint": "ShoulderRight", "rotation": {"quaternion": [0.92, 0, 0, 0.38]},
                 "shape": "targets/S45.obj.gz", "space": "posed", "pose": {"RightForeArm": {"euler_deg": [0, 0, 45]}}},
                {"name": "E90", "joint": "ElbowRight", "rotation": {"euler_deg": [0, 0, 90], "order": "XZY"},
                 "shape": {"object": "E90"}, "space": "rest"}]}).encode()
OBJ = (b"# garment\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
       b"f 1/1/1 2/1/1 3/1/1\nf 1//1 3//1 4//1\nf -4 -2 -1\n")
MEMORY_BOUND = 64 * 2**20  # bytes: far above what reading a few hundred bytes needs

mutation = st.lists(st.tuples(st.sampled_from(["flip", "insert", "delete", "cut", "repeat"]),
                              st.integers(0, 10**6), st.binary(min_size=1, max_size=8)), min_size=1, max_size=6)


def mutate(data, steps):
    data = bytearray(data)
    for kind, where, blob in steps:
        at = where % (len(data) + 1)
        if kind == "flip" and data:
            data[at % len(data)] ^= blob[0] or 1
        elif kind == "insert":
            data[at:at] = blob
        elif kind == "delete":
            del data[at:at + len(blob)]
        elif kind == "cut":
            del data[at:]
        elif kind == "repeat":
            data[at:at] = bytes(data[at:at + 16]) * (1 + blob[0] % 32)
    return bytes(data)


def bounded(read):
    tracemalloc.start()
    try:
        read()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < MEMORY_BOUND, f"reading took {peak / 2**20:.1f} MiB"


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_manifests_are_read_or_refused_with_a_manifest_error(steps):
    data = mutate(MANIFEST, steps)

    def read():
        # Bytes that are not UTF-8 become lone surrogates: text no file gives, which loads refuses all the same.
        try:
            mf.loads(data.decode("utf-8", "surrogateescape"), "m.json")
        except mf.ManifestError:
            pass

    bounded(read)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_objs_are_read_or_refused_with_an_obj_error(steps):
    data = mutate(OBJ, steps)

    def read():
        try:
            mesh = obj_io.parse_obj(data, "g.obj")
        except obj_io.ObjError:
            return
        assert mesh.positions.shape[1] == 3 and len(mesh.face_vertices) == int(mesh.face_sizes.sum())
        assert mesh.face_vertices.min(initial=0) >= 0 and mesh.face_vertices.max(initial=0) < len(mesh.positions)

    bounded(read)


@pytest.mark.parametrize("path", ["m.json"])
def test_load_reports_text_that_is_not_json(tmp_path, path):
    (tmp_path / path).write_bytes(MANIFEST[:40])
    with pytest.raises(mf.ManifestError):
        mf.load(str(tmp_path / path))


BONE_MAP = bone_map_io.format_map({"LeftCollar": "LeftShoulder", "LeftShoulder": "LeftArm", "RightShoulder": "RightArm",
                                   "RightElbow": "RightForeArm"}, "BIOVISION", "CMU").encode()
BVH = (b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
       b"Xrotation\n  JOINT Arm\n  {\n    OFFSET 1 0 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    End Site\n"
       b"    {\n      OFFSET 1 0 0\n    }\n  }\n}\nMOTION\nFrames: 3\nFrame Time: 0.0333\n0 0 0 0 0 0 0 0 0\n"
       b"1 2 3 4 5 6 7 8 9\n-1 -2 -3 -4 -5 -6 -7 -8 -9\n")
# The words a BVH file is made of, and some it should not hold: random files the reader walks deep into.
BVH_WORDS = st.sampled_from(["HIERARCHY", "ROOT", "JOINT", "End", "Site", "{", "}", "OFFSET", "CHANNELS", "MOTION", "motion",
                             "Frames:", "Frame", "Time:", "0", "1", "3", "6", "-1", "0.0333", "1e400", "nan", "x", "1_0",
                             "Xrotation", "Yrotation", "Zrotation", "Xposition", "\ufeff", "\ud800", "\x00"])
BVH_GAPS = st.sampled_from([" ", "\t", "\n", "\r\n", "\r", "\x0c", "\x85", "  "])
bvh_soup = st.lists(st.tuples(BVH_WORDS, BVH_GAPS), max_size=80).map(
    lambda parts: "HIERARCHY\n" + "".join(word + gap for word, gap in parts))


def check_bone_map(text):
    try:
        mapping, source_preset, target_preset = bone_map_io.parse(text, "m.json")
    except bone_map_io.BoneMapError as error:
        assert "\n" not in str(error) and str(error).startswith("m.json: ")
        return
    assert mapping and all(isinstance(k, str) and isinstance(v, str) for k, v in mapping.items())
    assert len(set(mapping.values())) == len(mapping)  # a target bone follows one bone
    assert not any(limits.name_error(name, "bone") for pair in mapping.items() for name in pair)
    assert bone_map_io.parse(bone_map_io.format_map(mapping, source_preset, target_preset)) == (
        mapping, source_preset, target_preset)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_bone_maps_are_read_or_refused_with_a_bone_map_error(steps):
    data = mutate(BONE_MAP, steps)
    bounded(lambda: check_bone_map(data.decode("utf-8", "surrogateescape")))


@settings(max_examples=200)
@given(st.text())
def test_any_text_is_a_bone_map_or_a_bone_map_error(text):
    check_bone_map(text)
    check_bone_map('{"bones": {' + text + "}}")


def check_bvh(text):
    try:
        clip = bvh_motion.check(text, "c.bvh")
    except bvh_motion.BvhError as error:
        assert "\n" not in str(error) and str(error).startswith("c.bvh: ")
        return
    assert clip.frames >= 1 and clip.channels >= 1
    assert all("\n" not in warning for warning in clip.warnings)
    again = bvh_motion.check(clip.text, "c.bvh")  # what it hands Blender's importer needs no mending again
    assert (again.frames, again.channels, again.changed) == (clip.frames, clip.channels, False)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(mutation)
def test_mutated_bvh_clips_are_read_or_refused_with_a_bvh_error(steps):
    data = mutate(BVH, steps)
    bounded(lambda: check_bvh(data.decode("utf-8", "surrogateescape")))


@settings(max_examples=300)
@given(bvh_soup)
def test_any_bvh_words_are_a_clip_or_a_bvh_error(text):
    check_bvh(text)


@settings(max_examples=100)
@given(st.text())
def test_any_text_is_a_clip_or_a_bvh_error(text):
    check_bvh(text)
    check_bvh(BVH.decode().replace("1 2 3", text, 1))


json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=False, allow_infinity=False) | st.text(alphabet='[]{}"\\ab\n'),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(alphabet='[]{}"\\a', max_size=4), inner,
                                                                max_size=3),
    max_leaves=30)


def depth(value):
    if isinstance(value, list):
        return 1 + max(map(depth, value), default=0)
    if isinstance(value, dict):
        return 1 + max(map(depth, value.values()), default=0)
    return 0


@given(json_values)
def test_the_json_depth_scan_counts_what_the_parser_nests(value):
    text = json.dumps(value, allow_nan=False)
    assert limits.json_depth(text) == depth(value)
    assert limits.json_depth(text + '"[{') == depth(value)  # an unclosed string at the end counts nothing
