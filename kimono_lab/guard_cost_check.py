"""What bounds the cost of a body guard: a Shrinkwrap's frame against the posed body and against
a coarse cage of it, on few garment vertices and on all of them.

    python scripts/guard_cost_check.py [--out bench/guard_cost.json] [--few 0.01] [--cage 0.1]

On the sample kimono driven by CMU 01_01 (as ``guard_check``'s ``cmu_01_01``, the body shown),
one Shrinkwrap (nearest surface point, outside mode, as the add-on's guard's first step)
against the body, or against ``--cage``, the body decimated to that share of its triangles and
skinned by the same bones, at rest. On ``--few`` of the garment's vertices (a vertex group,
seeded) or on all of them. Beside them the garment with no guard and with the add-on's guard
(its defaults). A Shrinkwrap on few vertices costs its target's search tree, built again every
frame because the target moves; on all of them, one search per garment vertex on top.
Frame times are medians, the ways interleaved in blocks of 8 frames (``guard_check``): a
benchmark, so run it on an otherwise idle machine.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from . import guard_check
from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FEW_GROUP = "KimonoCostFew"
SEED = 0
# Way -> (target: "body" or "cage", on few vertices only); None: no Shrinkwrap. "guard" is the
# add-on's guard.
WAYS = {"none": None, "body_few": ("body", True), "body_all": ("body", False), "cage_few": ("cage", True),
        "cage_all": ("cage", False), "guard": None}


def cage(body, ratio):
    """A copy of ``body`` decimated (collapse) to ``ratio`` of its triangles at rest, keeping its
    Armature modifiers (the decimated vertices keep blended weights), left out of renders."""
    import bpy

    copy = body.copy()
    copy.data = body.data.copy()
    copy.name = copy.data.name = f"{body.name} Cage"
    for collection in body.users_collection:
        collection.objects.link(copy)
    copy.shape_key_clear()
    for modifier in [m for m in copy.modifiers if m.type != "ARMATURE"]:
        copy.modifiers.remove(modifier)
    decimate = copy.modifiers.new("Decimate", "DECIMATE")
    decimate.ratio = ratio
    with bpy.context.temp_override(object=copy, active_object=copy):
        bpy.ops.object.modifier_move_to_index(modifier=decimate.name, index=0)
        bpy.ops.object.modifier_apply(modifier=decimate.name)
    copy.hide_render = True
    return copy


def setup(garment, body, few, ratio):
    """The ways' modifiers on ``garment`` (all shown): the Shrinkwraps, named for their way, and
    the add-on's guard. Returns the cage."""
    from kimono_addon.blender import scene_data
    from kimono_addon.blender.guard import body_guard

    rng = np.random.default_rng(SEED)
    scene_data.set_group_weights(garment, FEW_GROUP, (rng.random(len(garment.data.vertices)) < few).astype(float))
    coarse = cage(body, ratio)
    for way, spec in WAYS.items():
        if spec is None:
            continue
        target, only_few = spec
        modifier = garment.modifiers.new(way, "SHRINKWRAP")
        modifier.target = body if target == "body" else coarse
        modifier.wrap_method, modifier.wrap_mode = "NEAREST_SURFACEPOINT", "OUTSIDE"
        modifier.offset = 0.003
        modifier.vertex_group = FEW_GROUP if only_few else ""
    body_guard.add_body_guard(garment, body, viewport="EXACT")
    return coarse


def show(garment, way):
    """Only ``way``'s modifiers on."""
    from kimono_addon.blender.guard import body_guard

    for name, spec in WAYS.items():
        if spec is not None:
            garment.modifiers[name].show_viewport = name == way
    body_guard.set_ways(garment, "EXACT" if way == "guard" else "OFF")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "guard_cost.json"))
    parser.add_argument("--few", type=float, default=0.01, help="share of the garment's vertices in the few ways")
    parser.add_argument("--cage", type=float, default=0.1, help="share of the body's triangles the cage keeps")
    args = parser.parse_args(argv)

    import bpy

    from kimono_addon.blender import scene_data

    started = time.perf_counter()
    for _label, garment, body, start, end in guard_check.each_motion(["cmu_01_01"]):
        garment.kimono.enabled = True  # driven live, as it plays
        coarse = setup(garment, body, args.few, args.cage)
        seconds = guard_check.frame_times(garment, start, end, ways=list(WAYS), show=show)
        counts = {"garment_vertices": len(garment.data.vertices),
                  "few_vertices": int(np.count_nonzero(scene_data.group_weights(garment, [FEW_GROUP]))),
                  "body_vertices": len(body.data.vertices), "body_faces": len(body.data.polygons),
                  "cage_vertices": len(coarse.data.vertices), "cage_faces": len(coarse.data.polygons)}
    words = sys.argv[1:] if argv is None else argv
    frame_ms = {way: s * 1000.0 for way, s in seconds.items()}
    out = {"command": results_io.command("guard_cost_check.py", words, drop=("--out",)),
           "blender": bpy.app.version_string, "frames": [start, end], "counts": counts, "frame_ms": frame_ms,
           "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(f"garment {counts['garment_vertices']:,} vertices ({counts['few_vertices']:,} few); body "
          f"{counts['body_faces']:,} faces, cage {counts['cage_faces']:,}")
    print("| way | ms a frame | over no guard, ms |")
    print("| --- | ---: | ---: |")
    for way, ms in frame_ms.items():
        print(f"| {way} | {ms:.1f} | {ms - frame_ms['none']:.1f} |")
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0
