"""The what-if coarse cloth (kimono_lab/coarse_cloth.py): a coarser copy of the garment that carries
its shape back through a Surface Deform, leaving the garment as it was."""
import bpy
import numpy as np
import pytest
from helpers import scene_fingerprint

from kimono_addon.blender import scene_data
from kimono_addon.blender.examples import cloth
from kimono_addon.core import example_poses
from kimono_lab import coarse_cloth


def _evaluated(garment):
    return cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())


def test_a_coarse_copy_carries_the_skinned_shape_back_and_leaves_the_garment_as_it_was(example):
    assert example.import_targets() == {"FINISHED"}
    garment, rig = example.garment, example.rig
    bone = rig.pose.bones["RightArm"]
    bone.rotation_mode = "QUATERNION"
    garment.kimono.enabled = False
    for block in garment.data.shape_keys.key_blocks:
        block.value = 0.0  # skinning alone: what the copy carries
    bpy.context.view_layer.update()
    rest = _evaluated(garment)
    bone.rotation_quaternion = example_poses.about_axis("Z", [40])[0]
    bpy.context.view_layer.update()
    skinned = _evaluated(garment)
    bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    before = (scene_fingerprint(garment), [(m.name, m.show_viewport) for m in garment.modifiers])

    copy = coarse_cloth.coarse_copy(garment, 1)
    assert 0 < len(copy.data.vertices) < len(garment.data.vertices)
    assert [g.name for g in copy.vertex_groups] == [g.name for g in garment.vertex_groups]
    assert scene_data.group_weights(copy, ["ShoulderRight"])[:, 0].max() > 0  # the regions came along
    with coarse_cloth.bound_to(garment, copy):
        bpy.context.view_layer.update()
        assert np.abs(_evaluated(garment) - rest).max() < 1e-5  # bound at rest: nothing moves
        copy.modifiers["Armature"].show_viewport = True
        bone.rotation_quaternion = example_poses.about_axis("Z", [40])[0]
        bpy.context.view_layer.update()
        carried = _evaluated(garment)
        bone.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    # The copy's skinning, carried, is the garment's own to within a millimetre on most vertices.
    error = np.sqrt(((carried - skinned) ** 2).sum(1))
    assert np.median(error) < 1e-3 and np.abs(carried - rest).max() > 0.05
    name = copy.name
    coarse_cloth.remove(copy)
    assert name not in bpy.data.objects
    assert (scene_fingerprint(garment), [(m.name, m.show_viewport) for m in garment.modifiers]) == before


def test_the_coarse_copys_silk_weighs_as_much_and_bends_and_stretches_like_the_garments(example):
    garment = example.garment
    copy = coarse_cloth.coarse_copy(garment, 1)
    silk = dict(cloth.CLOTH)
    with coarse_cloth.matched_silk(garment, copy) as ratio:
        assert ratio > 1.2  # longer edges
        assert cloth.CLOTH["mass"] * len(copy.data.vertices) == pytest.approx(silk["mass"] * len(garment.data.vertices))
        assert cloth.CLOTH["tension_stiffness"] == pytest.approx(silk["tension_stiffness"] * ratio)
        assert cloth.CLOTH["bending_stiffness"] == pytest.approx(silk["bending_stiffness"] / ratio)
    assert cloth.CLOTH == silk
    with coarse_cloth.matched_silk(garment, copy, stiffness=False):
        assert cloth.CLOTH["tension_stiffness"] == silk["tension_stiffness"] and cloth.CLOTH["mass"] > silk["mass"]
    assert cloth.CLOTH == silk
    coarse_cloth.remove(copy)
