"""Real capture: CMU clip 01_01 (assets/mocap) drives the sample kimono through Blender's BVH
importer and the CMU preset; the actor's right arm moves the right sleeve (x < 0), not the left,
and no NaN reaches a key value."""
import json
import math
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest
from helpers import set_world_rotation

from kimono_addon.blender.retarget import transfer

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLIP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")
KIMONO = os.path.join(REPO, "assets", "kimono")
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")
FRAMES = range(1, 25)  # the first second at 24 fps: the arms drop from the T-pose


@pytest.fixture(scope="module")
def kimono_scene(tmp_path_factory):
    directory = str(tmp_path_factory.mktemp("kimono"))
    manifest = os.path.join(KIMONO, "manifest.json")  # the sample kimono, all 18 targets
    out = os.path.join(directory, "scene.blend")
    done = subprocess.run([sys.executable, CLI, "build", "--garment", "Kimono", "--manifest", manifest,
                           "--armature", os.path.join(KIMONO, "base.blend"), "--out", out],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return out


@pytest.fixture(scope="module")
def driven(kimono_scene):
    """Open the scene, import the clip, retarget by the detected presets, and record each frame."""
    from kimono_addon.blender.pipeline import motion

    bpy.ops.wm.open_mainfile(filepath=kimono_scene)
    scene = bpy.context.scene
    garment = bpy.data.objects["Kimono"]
    rig = garment.kimono.armature
    source = motion.import_bvh(CLIP, 0.056)
    mapping = transfer.map_for(source, rig)
    bones = transfer.bake_retarget(scene, source, rig, FRAMES[0], FRAMES[-1], bone_map=mapping)
    rest = np.empty(len(garment.data.vertices) * 3)
    garment.data.vertices.foreach_get("co", rest)
    record = {"rest": rest.reshape(-1, 3), "keys": [], "positions": [], "source": [], "target": []}
    names = [t.name for t in garment.kimono.targets]
    arms = {"RightArm": "RightArm", "LeftArm": "LeftArm"}
    for frame in FRAMES:
        scene.frame_set(frame)
        blocks = garment.data.shape_keys.key_blocks
        record["keys"].append({n: blocks[n].value for n in names})
        evaluated = garment.evaluated_get(bpy.context.evaluated_depsgraph_get())
        co = np.empty(len(evaluated.data.vertices) * 3)
        evaluated.data.vertices.foreach_get("co", co)
        record["positions"].append(co.reshape(-1, 3))
        record["source"].append({b: m[:, 1] for b, m in transfer.world_pose(source, arms).items()})
        record["target"].append({b: m[:, 1] for b, m in transfer.world_pose(rig, arms.values()).items()})
    record.update(mapping=mapping, bones=bones, source=record["source"], rig=rig, source_obj=source)
    return record


def test_cmu_preset_maps_the_arms_by_side(driven):
    mapping = driven["mapping"]
    for side in ("Left", "Right"):
        assert mapping[f"{side}Arm"] == f"{side}Arm" and mapping[f"{side}ForeArm"] == f"{side}ForeArm"
    # The actor's right is Blender's -X after the importer's axis conversion, as on the kimono.
    source, rig = driven["source_obj"], driven["rig"]
    def head(obj, bone):
        return (obj.matrix_world @ obj.data.bones[bone].head_local).x

    assert head(source, "RightArm") < 0 < head(source, "LeftArm")
    assert head(rig, "RightArm") < 0 < head(rig, "LeftArm")


def test_kimono_arms_point_where_the_actors_arms_point_on_every_frame(driven):
    for source, target in zip(driven["source"], driven["target"]):
        for bone in ("RightArm", "LeftArm"):
            np.testing.assert_allclose(target[bone], source[bone], atol=1e-3)
    # The arms drop within the first second.
    assert driven["source"][-1]["RightArm"][2] < driven["source"][0]["RightArm"][2] - 0.3


def test_right_arm_drop_moves_the_right_sleeve_and_the_shoulder_right_ratios(driven):
    keys = driven["keys"]
    right = [k for k in keys[0] if k.startswith("ShoulderRight")]
    change = max(abs(keys[-1][k] - keys[0][k]) for k in right)
    assert change > 0.5, (keys[0], keys[-1])
    rest, positions = driven["rest"], np.array(driven["positions"])
    right_sleeve = rest[:, 0] < -0.35  # beyond the right shoulder (x = -0.168) and elbow area
    left_sleeve = rest[:, 0] > 0.35
    moved = np.linalg.norm(positions[-1] - positions[0], axis=-1)
    assert moved[right_sleeve].mean() > 0.05
    # In 01_01 the right arm is down by the second frame while the left comes down over half a
    # second: each sleeve's height follows its own side's arm, not the other one mirrored.
    right_arm = np.array([s["RightArm"][2] for s in driven["source"]])
    left_arm = np.array([s["LeftArm"][2] for s in driven["source"]])
    right_height = positions[:, right_sleeve, 2].mean(axis=1)
    left_height = positions[:, left_sleeve, 2].mean(axis=1)
    widest = int(np.argmax(np.abs(right_arm - left_arm)))
    assert right_arm[widest] < left_arm[widest] - 0.2
    assert right_height[widest] < left_height[widest] - 0.05
    settle = int(np.argmin(left_arm[:14]))  # the left arm reaches down
    assert left_arm[settle] < left_arm[widest] - 0.2
    assert left_height[widest] - left_height[settle] > 0.05
    assert abs(right_height[widest] - right_height[settle]) < 0.03
    assert positions[:, right_sleeve, 0].mean() < 0 < positions[:, left_sleeve, 0].mean()


def test_no_nan_reaches_a_key_value(driven):
    values = np.array([list(k.values()) for k in driven["keys"]])
    assert np.all(np.isfinite(values))
    assert np.all(np.isfinite(np.array(driven["positions"])))


def test_cli_evaluate_with_bvh_retargets_and_writes_finite_keys(kimono_scene, tmp_path):
    out = tmp_path / "e.jsonl"
    done = subprocess.run([sys.executable, CLI, "evaluate", kimono_scene, "--bvh", CLIP, "--frames", "1:12", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "retargeted" in done.stderr and "(bake)" in done.stderr
    frames = [json.loads(line) for line in open(out)][1:]
    assert [f["frame"] for f in frames] == list(range(1, 13))
    for record in frames:
        assert all(math.isfinite(v) for v in record["keys"].values())
    shoulder = [n for n in frames[0]["keys"] if n.startswith("ShoulderRight")]
    assert max(abs(frames[-1]["keys"][n] - frames[0]["keys"][n]) for n in shoulder) > 0.5



def _baked_keys(kimono_scene, frames, keep_hinge):
    """Open the scene, bake the clip over ``frames`` and read the garment's key values."""
    from kimono_addon.blender.pipeline import motion

    bpy.ops.wm.open_mainfile(filepath=kimono_scene)
    scene = bpy.context.scene
    garment = bpy.data.objects["Kimono"]
    source = motion.import_bvh(CLIP, 1.0)
    transfer.bake_retarget(scene, source, garment.kimono.armature, frames[0], frames[-1], keep_hinge=keep_hinge)
    names = [t.name for t in garment.kimono.targets]
    keys = []
    for frame in frames:
        scene.frame_set(frame)
        keys.append({n: garment.data.shape_keys.key_blocks[n].value for n in names})
    return keys


def test_cli_live_retarget_gives_the_keys_of_a_bake_without_the_hinge(kimono_scene, tmp_path):
    """Live constraints hold each bone's rest correction, a constant: they cannot keep the
    elbow's hinge, a turn that depends on the pose. They give what a bake without it gives; the
    bake keeps the hinge, which on this clip changes the key values."""
    out = tmp_path / "live.jsonl"
    done = subprocess.run([sys.executable, CLI, "evaluate", kimono_scene, "--bvh", CLIP, "--retarget-mode", "live",
                           "--frames", "1:8", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "(live)" in done.stderr
    live = [json.loads(line)["keys"] for line in list(open(out))[1:]]
    unhinged = _baked_keys(kimono_scene, range(1, 9), keep_hinge=False)
    for baked, followed in zip(unhinged, live):
        for name, value in baked.items():
            assert followed[name] == pytest.approx(value, abs=1e-3), name
    hinged = _baked_keys(kimono_scene, range(1, 9), keep_hinge=True)
    assert max(abs(a[n] - b[n]) for a, b in zip(hinged, unhinged) for n in a) > 0.05


def _a_rest_copy(source, degrees=40.0, roll=0.7):
    """The clip's skeleton with an A rest (each arm chain turned down about the forward axis at
    the shoulder) and other bone rolls, without motion. Returns it and each bone's world turn."""
    from mathutils import Matrix

    copy = source.copy()
    copy.data = source.data.copy()
    copy.animation_data_clear()
    copy.name = copy.data.name = "CMU_A_rest"
    bpy.context.scene.collection.objects.link(copy)
    world = copy.matrix_world.to_3x3().normalized()
    turns = {}
    bpy.context.view_layer.objects.active = copy
    bpy.ops.object.mode_set(mode="EDIT")
    bones = copy.data.edit_bones
    for bone in bones:
        bone.use_connect = False
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        turn = Matrix.Rotation(math.radians(sign * degrees), 3, "Y")
        local = world.inverted() @ turn @ world
        pivot = bones[f"{side}Arm"].head.copy()
        chain = [bones[f"{side}Arm"]] + list(bones[f"{side}Arm"].children_recursive)
        for bone in chain:
            head, tail = bone.head.copy(), bone.tail.copy()
            bone.head, bone.tail = pivot + local @ (head - pivot), pivot + local @ (tail - pivot)
            turns[bone.name] = turn
    for i, bone in enumerate(bones):
        bone.roll += roll * (1 + i % 3)
    bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in copy.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    return copy, turns


def test_the_clip_on_an_a_rest_skeleton_with_other_rolls_gives_the_same_ratios(kimono_scene, capsys):
    """The same world motion (CMU 01_01) carried by the clip's T-rest skeleton and by an A-rest
    copy with other rolls: the kimono's ratios agree on every frame."""
    from mathutils import Matrix

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.blender.pipeline import motion

    bpy.ops.wm.open_mainfile(filepath=kimono_scene)
    scene = bpy.context.scene
    garment = bpy.data.objects["Kimono"]
    rig = garment.kimono.armature
    source = motion.import_bvh(CLIP, 0.056)
    frames = range(1, 13)
    names = [b.name for b in sorted(source.data.bones, key=lambda b: len(b.parent_recursive))]
    poses = {}
    for frame in frames:
        scene.frame_set(frame)
        poses[frame] = {n: (source.matrix_world.to_3x3().normalized() @ source.pose.bones[n].matrix.to_3x3()) for n in names}
    copy, turns = _a_rest_copy(source)
    world = copy.matrix_world.to_3x3().normalized()
    for side in ("Left", "Right"):
        rest_direction = world @ copy.data.bones[f"{side}Arm"].matrix_local.to_3x3().col[1]
        t_direction = source.matrix_world.to_3x3().normalized() @ source.data.bones[f"{side}Arm"].matrix_local.to_3x3().col[1]
        assert rest_direction.z < t_direction.z - 0.5  # arms down: an A rest
        assert abs(copy.data.bones[f"{side}Arm"].matrix_local.to_3x3().col[0].dot(
            source.data.bones[f"{side}Arm"].matrix_local.to_3x3().col[0])) < 0.99  # another roll
    rest_t = {n: source.matrix_world.to_3x3().normalized() @ source.data.bones[n].matrix_local.to_3x3() for n in names}
    for frame in frames:
        for n in names:  # parents first: world = G(t) turn^-1 R_A_rest, G(t) = R_T(t) R_T_rest^-1
            rest_a = world @ copy.data.bones[n].matrix_local.to_3x3()
            target = poses[frame][n] @ rest_t[n].inverted() @ turns.get(n, Matrix.Identity(3)).inverted() @ rest_a
            set_world_rotation(copy, copy.pose.bones[n], target)
        for pose_bone in copy.pose.bones:
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
    database = garment_model.database_of(garment)
    ratios = {}
    for skeleton in (source, copy):
        transfer.bake_retarget(scene, skeleton, rig, frames[0], frames[-1])
        rows = []
        for frame in frames:
            scene.frame_set(frame)
            rows.append([garment.data.shape_keys.key_blocks[t.name].value for t in database.targets])
        ratios[skeleton.name] = np.array(rows)
    gap = float(np.max(np.abs(ratios[source.name] - ratios[copy.name])))
    with capsys.disabled():
        print(f"\n  CMU 01_01 on T rest vs A rest + rolls: largest key value gap {gap:.2e} over {len(frames)} frames")
    assert gap < 1e-3
    assert np.max(np.abs(ratios[source.name][-1] - ratios[source.name][0])) > 0.5


HINGE_FRAMES = range(1, 145)  # the first 6 s: the arms drop from the T and the elbows bend


@pytest.fixture(scope="module")
def hinge_runs(kimono_scene):
    """The clip baked over ``HINGE_FRAMES`` without the hinge and with it: the world frames of
    the source's mapped bones and of the rig's, as evaluated, and the rig's rest and front."""
    from kimono_addon.blender.pipeline import motion

    bpy.ops.wm.open_mainfile(filepath=kimono_scene)
    scene = bpy.context.scene
    rig = bpy.data.objects["Kimono"].kimono.armature
    source = motion.import_bvh(CLIP, 0.056)
    mapping = transfer.map_for(source, rig)
    runs = {}
    for keep in (False, True):
        transfer.bake_retarget(scene, source, rig, HINGE_FRAMES[0], HINGE_FRAMES[-1], bone_map=mapping, keep_hinge=keep)
        frames = {"source": {b: [] for b in mapping}, "rig": {b: [] for b in mapping.values()}}
        for frame in HINGE_FRAMES:
            scene.frame_set(frame)
            for bone, m in transfer.world_pose(source, mapping).items():
                frames["source"][bone].append(m)
            for bone, m in transfer.world_pose(rig, mapping.values()).items():
                frames["rig"][bone].append(m)
        runs[keep] = {side: {b: np.array(v) for b, v in bones.items()} for side, bones in frames.items()}
    return {"runs": runs, "mapping": mapping, "rest": transfer.world_rest(rig), "forward": transfer.facing(rig),
            "hinges": transfer.elbow_hinges(rig, mapping.values())}


def _off_hinge_degrees(record, keep):
    """Forearm -> (off-hinge angle per frame, elbow bend per frame), degrees."""
    from kimono_addon.core import retarget as rt

    rest, rig = record["rest"], record["runs"][keep]["rig"]
    out = {}
    for fore, upper in record["hinges"].items():
        axis = rt.hinge_axis(rest[upper], rest[fore], record["forward"])
        local = (rest[upper].T @ rest[fore]).T @ np.swapaxes(rig[upper], -1, -2) @ rig[fore]
        along_u, along_f = rig[upper][:, :, 1], rig[fore][:, :, 1]
        bend = np.arctan2(np.linalg.norm(np.cross(along_u, along_f), axis=-1), np.sum(along_u * along_f, axis=-1))
        out[fore] = (np.degrees(rt.off_hinge_angle(local, axis)), np.degrees(bend))
    return out


def test_the_baked_elbows_bend_about_the_rigs_hinge(hinge_runs, capsys):
    """On CMU 01_01 the rest correction alone bends the sample rig's forearms some 30 degrees off
    their hinge (the upper arm's roll comes from the rests, not from the actor's elbow); the
    bake keeps them on it: to float precision where the elbow is bent past the blend, and less
    off than before on every frame of the blend."""
    from kimono_addon.core import retarget as rt

    assert set(hinge_runs["hinges"]) == {"LeftForeArm", "RightForeArm"}
    before, after = _off_hinge_degrees(hinge_runs, False), _off_hinge_degrees(hinge_runs, True)
    for fore in hinge_runs["hinges"]:
        (old, bend), (new, _) = before[fore], after[fore]
        with capsys.disabled():
            print(f"\n  {fore} off its hinge: median / p95 {np.median(old):.2f} / {np.percentile(old, 95):.2f} deg before, "
                  f"{np.median(new):.3f} / {np.percentile(new, 95):.2f} deg after")
        assert np.median(old) > 20.0  # the clip shows what the hinge fixes
        full = bend >= rt.HINGE_BLEND[1]
        assert full.mean() > 0.5 and (bend < rt.HINGE_BLEND[1]).any()
        assert new[full].max() < 0.01
        assert np.all(new <= old + 0.01)
        # The blend's frames (under a sixth of these) are off by at most their share of today's.
        assert np.percentile(new, 95) < 10.0


def test_with_the_hinge_every_bone_still_points_where_the_actors_does(hinge_runs):
    for keep, run in hinge_runs["runs"].items():
        for source_bone, rig_bone in hinge_runs["mapping"].items():
            a, b = run["source"][source_bone][:, :, 1], run["rig"][rig_bone][:, :, 1]
            chord = np.linalg.norm(a - b, axis=-1)
            assert np.degrees(2 * np.arcsin(np.clip(chord / 2, 0, 1))).max() < 0.03, (keep, rig_bone)
    # Only the arms' twists changed: the upper arms and forearms, not the other bones.
    for bone in hinge_runs["mapping"].values():
        same = np.allclose(hinge_runs["runs"][False]["rig"][bone], hinge_runs["runs"][True]["rig"][bone], atol=1e-5)
        assert same == (bone not in ("LeftArm", "LeftForeArm", "RightArm", "RightForeArm")), bone
