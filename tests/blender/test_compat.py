"""The version shims in kimono_addon.blender.compat, on whichever Blender runs the tests."""
import bpy

from kimono_addon.blender import compat
from kimono_addon.blender.guard import node_groups


def _modifier_with_inputs():
    garment = bpy.data.objects.new("Garment", bpy.data.meshes.new("Garment"))
    bpy.context.scene.collection.objects.link(garment)
    tree = node_groups.tagged_tree("CompatTest", "compat_test", 1,
                                   [("Geometry", "NodeSocketGeometry"), ("Body", "NodeSocketObject"),
                                    ("Weight", "NodeSocketFloat")], lambda tree: None)
    modifier = garment.modifiers.new("Test", "NODES")
    modifier.node_group = tree
    ids = {name: node_groups.input_identifier(tree, name) for name in ("Body", "Weight")}
    return modifier, ids


def test_geometry_node_inputs_round_trip():
    modifier, ids = _modifier_with_inputs()
    body = bpy.data.objects.new("Body", bpy.data.meshes.new("Body"))
    compat.set_modifier_input(modifier, ids["Body"], body)
    compat.set_modifier_input(modifier, ids["Weight"], 0.25)
    assert compat.modifier_input(modifier, ids["Body"]) == body
    assert compat.modifier_input(modifier, ids["Weight"]) == 0.25
    assert compat.modifier_inputs(modifier) == {ids["Body"]: body, ids["Weight"]: 0.25}


def test_a_field_input_reads_an_attribute_and_back():
    modifier, ids = _modifier_with_inputs()
    assert compat.modifier_input_attribute(modifier, ids["Weight"]) == ""
    compat.set_modifier_input_attribute(modifier, ids["Weight"], "Sleeves")
    assert compat.modifier_input_attribute(modifier, ids["Weight"]) == "Sleeves"
    compat.set_modifier_input_attribute(modifier, ids["Weight"], "")
    assert compat.modifier_input_attribute(modifier, ids["Weight"]) == ""


def test_engines_by_plain_name():
    scene = bpy.context.scene
    for name in compat.ENGINE_IDS:
        identifier = compat.set_engine(scene, name)
        assert identifier in compat.ENGINE_IDS[name] and scene.render.engine == identifier


def test_video_output():
    settings = bpy.context.scene.render.image_settings
    compat.set_video_output(settings)
    assert settings.file_format == "FFMPEG"
