"""How much a frame costs with each way of driving the keys, and whether it is on time.

    python scripts/measure_handlers.py [--density 4] [--frames 96] [--repeats 3]

Measures ``scene.frame_set`` plus reading the evaluated garment back (``foreach_get``) on the
example garment, animated from T to A by its action, for:

  pre+post  the add-on as shipped: the pre handler predicts the pose from the F-curves, the post
            handler checks it and finds nothing to write (one evaluation per frame);
  post      only the post handler (as with constraints on the bones): it writes after Blender has
            evaluated, so Blender evaluates the garment a second time;
  pre-late  a pre handler that reads the evaluated pose (the obvious way): one evaluation, but the
            shapes are those of the previous frame;
  baked     the same values as F-curves on the keys, no add-on code (Blender's own cost).

Prints a table and the share of frames whose shape was wrong (not the blend for that frame).
"""
import argparse
import os
import statistics
import sys
import tempfile
import time

import bpy
import numpy as np

import kimono_addon
from kimono_addon.blender import garment as garment_model
from kimono_addon.blender.drive import baking, python_backend, runtime

from . import example_garment


def evaluated_positions(garment, depsgraph, buffer):
    mesh = garment.evaluated_get(depsgraph).data
    mesh.vertices.foreach_get("co", buffer)
    return buffer


def late_pre_handler(scene, depsgraph=None):
    """The naive pre handler: reads the pose Blender evaluated for the *previous* frame."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for garment in [o for o in scene.objects if garment_model.is_driven(o)]:
        runtime.drive_from_pose(garment, depsgraph)


def swap_handlers(pre, post):
    for handler_list, function in ((bpy.app.handlers.frame_change_pre, pre), (bpy.app.handlers.frame_change_post, post)):
        for existing in list(handler_list):
            if getattr(existing, "__module__", "").endswith("blender.handlers") or existing is late_pre_handler:
                handler_list.remove(existing)
        if function is not None:
            handler_list.append(function)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--density", type=int, default=4, help="example garment density (4: about 20k vertices)")
    parser.add_argument("--frames", type=int, default=96)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    kimono_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    rig, garment = example_garment.build_example_scene(density=args.density)
    with tempfile.TemporaryDirectory() as folder:
        manifest = example_garment.write_example_targets(garment, rig, folder)
        bpy.context.view_layer.objects.active = garment
        bpy.ops.kimono.import_targets(filepath=manifest)
    example_garment.animate_t_to_a(rig, 1, args.frames)
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    buffer = np.empty(len(garment.data.vertices) * 3)

    # Reference shapes: the blend for each frame's pose, from the shipped python_backend.
    reference = {}
    for frame in range(1, args.frames + 1):
        scene.frame_set(frame)
        reference[frame] = evaluated_positions(garment, depsgraph, buffer).copy()

    def run(label):
        times, wrong = [], 0
        for _ in range(args.repeats):
            scene.frame_set(args.frames)
            for frame in range(1, args.frames + 1):
                start = time.perf_counter()
                scene.frame_set(frame)
                positions = evaluated_positions(garment, depsgraph, buffer)
                times.append(time.perf_counter() - start)
                wrong += np.abs(positions - reference[frame]).max() > 1e-6
        return label, statistics.median(times) * 1e3, wrong / (args.repeats * args.frames)

    rows = [run("pre+post")]
    swap_handlers(None, python_backend.on_frame_change_post)
    rows.append(run("post"))
    swap_handlers(late_pre_handler, None)
    rows.append(run("pre-late"))
    swap_handlers(python_backend.on_frame_change_pre, python_backend.on_frame_change_post)
    baking.bake(bpy.context, garment, 1, args.frames)
    rows.append(run("baked"))
    baked_ms = rows[-1][1]

    print(f"garment: {len(garment.data.vertices)} vertices, {len(garment.kimono.targets)} targets, "
          f"{args.frames} frames x {args.repeats}, Blender {bpy.app.version_string}")
    print(f"{'way':10} {'ms/frame':>9} {'vs baked':>9} {'wrong frames':>13}")
    for label, ms, wrong in rows:
        print(f"{label:10} {ms:9.3f} {ms / baked_ms:9.2f} {wrong:12.0%}")
    kimono_addon.unregister()
    sys.stdout.flush()
    os._exit(0)  # the bpy 4.2 wheel can crash in Python's own shutdown


if __name__ == "__main__":
    main()
