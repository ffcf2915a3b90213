"""`make demo` end to end, tiny: every step runs and writes what the README lists."""
import json
import os
import subprocess
import sys

import bpy

from kimono_addon.blender.guard import body_guard

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEMO = os.path.join(REPO, "scripts", "demo.py")


def test_the_demo_runs_every_step_on_the_sample_kimono(tmp_path):
    out = tmp_path / "demo"
    args = [sys.executable, DEMO, "--garment", "kimono", "--frames", "3", "--resolution", "32x24", "--samples", "1",
            "--engine", "WORKBENCH", "--out-dir", str(out)]
    done = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "automatic regions: 10143 vertices" in done.stdout
    assert "body guard: 'Kimono' kept outside 'Body'" in done.stdout
    for name in ("scene.blend", "cloth.blend", "contact_sheet.png", "ratios.png", "mocap_contact_sheet.png",
                 "mocap_ratios.png", "live.mp4", "skinning.mp4", "cloth.mp4", "mocap.mp4"):
        assert (out / name).stat().st_size > 0, name
    for clip in ("live", "skinning", "cloth", "mocap"):
        assert sorted(os.listdir(out / clip)) == [f"frame_{f:04d}.png" for f in (1, 2, 3)], clip
    header, *frames = map(json.loads, (out / "evaluate.jsonl").read_text().splitlines())
    assert header["frames"] == [1, 3] and len(frames) == 3
    # Refuses to write over what it wrote, unless asked.
    again = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert again.returncode != 0 and "--overwrite" in again.stderr
    # The scene it built carries the guard, on the whole garment; the cloth copy has it switched off.
    bpy.ops.wm.open_mainfile(filepath=str(out / "scene.blend"))
    guard = body_guard.guard_modifiers(bpy.data.objects["Kimono"])
    assert len(guard) == 3 and guard[0].vertex_group == "" and body_guard.ways(guard[0].id_data) == ("FAST", "EXACT")
    bpy.ops.wm.open_mainfile(filepath=str(out / "cloth.blend"))
    garment = bpy.data.objects["Kimono"]
    assert not any(m.show_render for m in body_guard.guard_modifiers(garment))
    assert any(m.type == "CLOTH" for m in garment.modifiers)
