"""The sidebar panel and the import menu entry. Headless Blender draws no UI, so the panel's
draw code runs against a recording stand-in for ``UILayout``."""
import bpy
import pytest

from kimono_addon.blender import panel
from kimono_addon.blender.drive import runtime
from kimono_addon.blender.targets import operators


class RecordingLayout:
    """Accepts every UILayout call, remembering what was shown."""

    def __init__(self, log):
        self.log = log

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.log.append((name, args, kwargs))
            return RecordingLayout(self.log) if name in {"row", "column", "box", "split"} else _Operator(self.log)
        return call


class _Operator:
    def __init__(self, log):
        self.log = log

    def __setattr__(self, name, value):
        if name == "log":
            object.__setattr__(self, name, value)
        else:
            self.log.append(("set", (name, value), {}))


def draw(context):
    log = []
    fake = type("FakePanel", (), {"layout": RecordingLayout(log), "_draw_joints": panel.KIMONO_PT_garment._draw_joints})()
    panel.KIMONO_PT_garment.draw(fake, context)
    return log


def _labels(log):
    return [kwargs.get("text", "") for name, args, kwargs in log if name in {"label", "progress"}]


def test_panel_shows_joints_bars_and_warnings(example):
    context = bpy.context
    example.import_targets()
    example.rig.pose.bones["RightArm"].rotation_quaternion = (0.95, 0.0, 0.31, 0.0)
    bpy.context.view_layer.update()
    log = draw(context)
    bars = [kwargs for name, args, kwargs in log if name == "progress"]
    assert len(bars) == 14
    assert any(b["text"].startswith("ShoulderRight_00") for b in bars)
    assert all(0.0 <= b["factor"] <= 1.0 for b in bars)
    shown_ops = [args[0] for name, args, kwargs in log if name == "operator"]
    for op in ("kimono.import_targets", "kimono.mirror_targets", "kimono.bake", "kimono.clear_bake", "kimono.go_to_target_pose",
               "kimono.auto_thresholds", "kimono.auto_powers", "kimono.auto_regions", "kimono.add_body_guard"):
        assert op in shown_ops
    example.garment.kimono.joints["ElbowLeft"].bone = "Missing"
    bpy.context.scene.frame_set(2)
    assert any("Missing" in text for text in _labels(draw(context)))


def test_panel_without_a_mesh_selected(blank):
    log = draw(bpy.context)
    assert _labels(log) == ["Select the garment mesh"]


def test_import_is_in_the_file_import_menu():
    functions = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert operators._menu_import in functions


def test_sliders_widen_for_values_outside_zero_one(example):
    import numpy as np

    example.import_targets()
    key = example.garment.data.shape_keys
    entry = runtime.compiled(example.garment)
    ratios = np.zeros(len(entry.key_indices))
    ratios[0], ratios[1] = 1.7, -0.4
    runtime._widen_sliders(key, entry.key_indices, ratios)
    first, second = key.key_blocks[int(entry.key_indices[0])], key.key_blocks[int(entry.key_indices[1])]
    assert first.slider_max == 2.0 and second.slider_min == -1.0
    first.value = 1.7
    assert first.value == pytest.approx(1.7)
