"""Popping on real motion: per frame, the largest change of any garment vertex's shape-key offset
(the driven garment minus the same garment skinned only, no guard) per degree the driving joints
turn (the largest angle between consecutive local rotations of the joints' bones, floored at
0.5 degrees so a still frame does not divide by nothing). A database that blends its examples
changes the offset smoothly with the pose; one that switches between them jumps.

    python scripts/popping_check.py [--scene SCENE.blend] [--bvh CLIP.bvh] [--out bench/popping.json]

Without ``--scene`` it builds the sample as the demo does (its manifest, Automatic Regions). The
rate's math (``rates``) is pure numpy, tested in ``tests/lab/test_popping.py``.
"""
import argparse
import json
import os
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")
FLOOR_DEG = 0.5
GOAL_MM_PER_DEG = 20.0


def turn_degrees(rotations):
    """(F, J, 4) local rotations (w, x, y, z) per frame and joint -> (F - 1,) the largest angle
    any joint turns between consecutive frames, in degrees."""
    q = np.asarray(rotations, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    dots = np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=-1)), 0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dots)).max(axis=1)


def rates(offset_steps_mm, turns_deg, floor_deg=FLOOR_DEG):
    """Millimetres per degree per frame: the largest vertex step of the offset over the turn."""
    return np.asarray(offset_steps_mm, dtype=float) / np.maximum(np.asarray(turns_deg, dtype=float), floor_deg)


def summary(frames, steps_mm, turns_deg, goal=GOAL_MM_PER_DEG):
    per_degree = rates(steps_mm, turns_deg)
    worst = int(np.argmax(per_degree)) if len(per_degree) else 0
    return {"frames": len(per_degree), "over_goal": int(np.sum(per_degree > goal)), "goal_mm_per_deg": goal,
            "worst_mm_per_deg": round(float(per_degree[worst]), 2) if len(per_degree) else 0.0,
            "worst_frame": int(frames[worst + 1]) if len(per_degree) else None,
            "worst_step_mm": round(float(steps_mm[worst]), 2) if len(per_degree) else 0.0,
            "worst_turn_deg": round(float(turns_deg[worst]), 2) if len(per_degree) else 0.0,
            "median_mm_per_deg": round(float(np.median(per_degree)), 3) if len(per_degree) else 0.0,
            "per_frame_mm_per_deg": [round(float(v), 3) for v in per_degree]}


def _positions(bpy, garment):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = garment.evaluated_get(depsgraph).data
    out = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", out)
    return out.reshape(-1, 3)


def measure(garment, frames):
    """(steps mm (F-1,), turns deg (F-1,)) of ``garment`` over ``frames``, as the add-on drives it."""
    import bpy

    from kimono_addon.blender.drive import pose_reading

    rig = garment.kimono.armature
    bones = [j.bone for j in garment.kimono.joints]
    blocks = [garment.data.shape_keys.key_blocks[t.name] for t in garment.kimono.targets]
    for modifier in garment.modifiers:  # no guard: the offset is the shape keys' alone
        if modifier.type == "NODES":
            modifier.show_viewport = False
    scene = bpy.context.scene
    offsets, rotations = [], []
    for frame in frames:
        scene.frame_set(frame)
        driven = _positions(bpy, garment)
        evaluated = rig.evaluated_get(bpy.context.evaluated_depsgraph_get())
        rotations.append([pose_reading.local_rotation(evaluated, b) for b in bones])
        for block in blocks:
            block.mute = True
        skinned = _positions(bpy, garment)
        for block in blocks:
            block.mute = False
        offsets.append((driven - skinned).astype(np.float32))
    offsets = np.array(offsets)
    steps = np.linalg.norm(offsets[1:] - offsets[:-1], axis=-1).max(axis=1) * 1000.0
    return steps, turn_degrees(rotations)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", help="a driven scene (default: the sample built as the demo builds it)")
    parser.add_argument("--bvh", default=CLIP)
    parser.add_argument("--frames", help="A:B (default: the clip's)")
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "popping.json"))
    args = parser.parse_args(argv)

    import tempfile

    import bpy

    from kimono_addon.blender.pipeline import build, motion, scene

    started = time.perf_counter()
    scene.ensure_registered()
    with tempfile.TemporaryDirectory() as folder:
        path = args.scene
        if not path:
            path = os.path.join(folder, "sample.blend")
            build.build("Kimono", os.path.join(REPO, "assets", "kimono", "manifest.json"),
                        os.path.join(REPO, "assets", "kimono", "base.blend"), path, auto_regions=True)
        scene.open_blend(path)
    garment = scene.driven_garments()[0]
    motion.retarget_bvh(args.bvh, None, [garment], args.frames)
    start, end, _ = scene.frame_range(args.frames, bpy.context.scene)
    frames = list(range(start, end + 1))
    steps, turns = measure(garment, frames)
    result = {"blender": bpy.app.version_string, "clip": os.path.basename(args.bvh), "scene": args.scene or "sample",
              "garment": garment.name, "targets": len(garment.kimono.targets), "mode": garment.kimono.mode,
              "fallback": garment.kimono.fallback, **summary(frames, steps, turns),
              "seconds": round(time.perf_counter() - started, 1)}
    temporary = args.out + ".partial"
    with open(temporary, "w") as handle:
        json.dump(result, handle, indent=1)
        handle.write("\n")
    os.replace(temporary, args.out)
    print(f"wrote {args.out}: {result['over_goal']} of {result['frames']} frames above {GOAL_MM_PER_DEG:g} mm per degree, "
          f"worst {result['worst_mm_per_deg']} at frame {result['worst_frame']}")
    return 0
