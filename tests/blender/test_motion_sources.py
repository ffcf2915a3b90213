"""Motion from any library on the command line: a Biovision-named clip found by its preset, a
clip with made-up bone names by its structure or a bone map file, an FBX clip; bad bone maps are
one clear error with nothing written."""
import json
import os
import re

import numpy as np
import pytest
from test_cli import CMU_01_01, cli, delivery, scene  # noqa: F401 (fixtures)
from test_lifecycle import run_blender_python

from kimono_addon.core import presets
from kimono_lab.example_garment import ARM_BONES

pytestmark = pytest.mark.skipif(not os.path.isfile(CMU_01_01), reason="the CMU 01_01 clip is not in this checkout")
FRAMES = "1:40"
BIOVISION = {"LeftShoulder": "LeftCollar", "LeftArm": "LeftShoulder", "LeftForeArm": "LeftElbow", "LeftHand": "LeftWrist",
             "RightShoulder": "RightCollar", "RightArm": "RightShoulder", "RightForeArm": "RightElbow",
             "RightHand": "RightWrist", "Spine": "Chest", "Spine1": "Chest2", "LeftUpLeg": "LeftHip", "LeftLeg": "LeftKnee",
             "LeftFoot": "LeftAnkle", "RightUpLeg": "RightHip", "RightLeg": "RightKnee", "RightFoot": "RightAnkle"}


def _joint_names(text):
    return re.findall(r"(?:ROOT|JOINT)\s+(\S+)", text)


def _renamed_clip(path, rename):
    text = open(CMU_01_01).read()
    text = re.sub(r"((?:ROOT|JOINT)\s+)(\S+)", lambda m: m.group(1) + rename.get(m.group(2), m.group(2)), text)
    path.write_text(text)
    return path


def _keys(scene_path, tmp_path, *motion, frames=FRAMES):
    out = tmp_path / f"e{abs(hash(motion))}.jsonl"
    done = cli("evaluate", scene_path, *motion, *(["--frames", frames] if frames else []), "--out", out)
    lines = [json.loads(line) for line in open(out)][1:]
    return np.array([[line["keys"][k] for k in sorted(line["keys"])] for line in lines]), done


@pytest.fixture(scope="module")
def reference(scene, tmp_path_factory):  # noqa: F811
    keys, _ = _keys(scene, tmp_path_factory.mktemp("cmu"), "--bvh", CMU_01_01, "--bvh-scale", "0.056")
    assert np.ptp(keys, axis=0).max() > 0.1  # the clip moves the keys
    return keys


def test_a_biovision_clip_is_found_by_its_hierarchy(scene, reference, tmp_path):  # noqa: F811
    clip = _renamed_clip(tmp_path / "biovision.bvh", BIOVISION)
    keys, _ = _keys(scene, tmp_path, "--bvh", clip, "--bvh-scale", "0.056")
    np.testing.assert_allclose(keys, reference, atol=1e-5)


def test_made_up_names_by_structure_or_by_a_bone_map(scene, reference, tmp_path):  # noqa: F811
    names = _joint_names(open(CMU_01_01).read())
    rename = {n: f"joint{i:02d}" for i, n in enumerate(names)}
    clip = _renamed_clip(tmp_path / "anonymous.bvh", rename)
    keys, done = _keys(scene, tmp_path, "--bvh", clip, "--bvh-scale", "0.056")
    np.testing.assert_allclose(keys, reference, atol=1e-5)
    # The same motion through a bone map file: the presets' own pairs, under the new names.
    pairs, _, _ = presets.bone_map(names, list(ARM_BONES))
    bone_map = tmp_path / "map.json"
    bone_map.write_text(json.dumps({"format": 1, "bones": {rename[s]: t for s, t in pairs.items()}}))
    keys, _ = _keys(scene, tmp_path, "--bvh", clip, "--bvh-scale", "0.056", "--bone-map", bone_map)
    np.testing.assert_allclose(keys, reference, atol=1e-5)


BAD_MAPS = [
    ({"bones": {"NoSuchBone": "LeftArm", "LeftForeArm": "LeftForeArm"}}, "source bone 'NoSuchBone' is not in"),
    ({"bones": {"LeftArm": "LeftArm", "LeftForeArm": "LeftArm"}}, "target bone 'LeftArm' is mapped twice"),
    ({"bones": {"LeftArm": "LeftArm", "LeftForeArm": "LeftForeArm"}}, "nothing drives 'RightArm', 'RightForeArm'"),
    ({"bones": {"LeftArm": "NoSuchTarget"}}, "target bone 'NoSuchTarget' is not in"),
    ({"bones": {}}, "'bones' must be a non-empty object"),
    ("[1, 2", "not valid JSON"),
]


@pytest.mark.parametrize("bad, words", BAD_MAPS, ids=[f"map-{i}" for i in range(len(BAD_MAPS))])
def test_a_bad_bone_map_is_one_clear_error_with_nothing_written(scene, tmp_path, bad, words):  # noqa: F811
    bone_map = tmp_path / "bad.json"
    bone_map.write_text(bad if isinstance(bad, str) else json.dumps(bad))
    out = tmp_path / "e.jsonl"
    done = cli("evaluate", scene, "--bvh", CMU_01_01, "--bvh-scale", "0.056", "--bone-map", bone_map, "--frames", "1:4",
               "--out", out, expect=2)
    assert words in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not out.exists()


@pytest.mark.whole_pipeline
def test_an_fbx_clip_made_by_blenders_exporter_drives_like_its_bvh(scene, tmp_path):  # noqa: F811
    fbx = tmp_path / "clip.fbx"
    run_blender_python(f"""
        import json
        import bpy
        import addon_utils
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        addon_utils.enable("io_anim_bvh", default_set=False)
        addon_utils.enable("io_scene_fbx", default_set=False)
        bpy.context.scene.render.fps = 24
        bpy.ops.import_anim.bvh(filepath={CMU_01_01!r}, global_scale=0.056, use_fps_scale=True, update_scene_fps=False,
                                update_scene_duration=True, rotate_mode="QUATERNION")
        bpy.ops.export_scene.fbx(filepath={str(fbx)!r}, object_types={{"ARMATURE"}}, bake_anim=True,
                                 add_leaf_bones=False, bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False)
        print("RESULT " + json.dumps(True))
    """, tmp_path)
    # Blender's FBX importer starts a clip's time 0 at frame 1 (its default offset), the exporter
    # wrote the scene's frame 1 at time 1/24: the clip's own frames, whole, are compared.
    keys, _ = _keys(scene, tmp_path, "--fbx", fbx, frames=None)
    whole, _ = _keys(scene, tmp_path, "--bvh", CMU_01_01, "--bvh-scale", "0.056", frames=None)
    assert keys.shape == whole.shape
    np.testing.assert_allclose(keys, whole, atol=1e-4)


def test_an_fbx_that_is_not_one_is_refused(scene, tmp_path):  # noqa: F811
    fake = tmp_path / "fake.fbx"
    fake.write_bytes(b"not a scene at all" * 10)
    done = cli("evaluate", scene, "--fbx", fake, "--frames", "1:4", expect=2)
    assert "not an FBX file" in done.stderr and "Traceback" not in done.stderr
