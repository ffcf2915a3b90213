"""The body guard searched part by part (``guard_parts``) on the sample kimono: how deep the
garment still goes into the body, and what a frame costs.

    python scripts/guard_parts_check.py [--out bench/guard_parts.json] [--frames 4]
                                        [--motions t_to_a cmu_01_01 arm_range]

The motions are those of ``guard_check`` (T -> A, CMU 01_01, the arms across their range), the
garment driven live in mode ``paper``. Ways (``WAYS``): ``none`` (no guard); ``every_vertex``,
a part per bone and every garment vertex searched in every part once; ``parts``, the add-on's
fast guard (``kimono_addon.blender.guard.parts``: the parts merged where the skin is shared and
kept where the garment covers them, a part's vertices searched only near its posed bounding
box, all parts twice); ``parts_one_pass``, the same once. On ``--frames`` frames spread over
each motion, the garment vertices deeper than 2 mm inside the posed body (rays, then the exact
winding number, as ``guard_check`` counts them) and the deepest; on every frame, the largest
vertex step from the previous frame (as ``guard_check``'s). Then the median time of a frame
(``frame_set`` and the garment evaluated, the body shown) over the motion's first ``TIMED``
frames, timed once per way in order and once in the reverse order: a benchmark, so run it on an
otherwise idle machine.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from kimono_addon.core.body_parts import SHARED

from . import fidelity_motion, guard_check, guard_parts
from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADD_ON = "the add-on's fast guard"
# Way -> guard_parts.add's settings (None: no guard).
WAYS = {"none": None,
        "every_vertex": {},
        "parts": ADD_ON,
        "parts_one_pass": {"shared": SHARED, "covered_only": True, "boxed": True, "passes": 1}}
TIMED = 24


def setup(way, garment, body):
    """``way``'s guard on ``garment`` (none for ``none``); the candidates per part."""
    from kimono_addon.blender.guard import body_guard, parts

    if WAYS[way] is None:
        return {}
    if WAYS[way] == ADD_ON:
        modifier = parts.add_parts_guard(garment, body)
        body_guard.to_last(garment, modifier)
        return {name: len(garment.data.vertices) for name, _indices in parts.parts(garment, body)}
    _modifier, counts = guard_parts.add(garment, body, **WAYS[way])
    return counts


def teardown(garment):
    from kimono_addon.blender.guard import parts

    guard_parts.remove(garment)
    parts.remove_parts_guard(garment)


def depths(garment, body, frames):
    """Per frame, the vertices deeper than 2 mm by winding and the deepest (mm)."""
    import bpy

    from kimono_addon.blender.examples import cloth

    rows = {}
    for frame in frames:
        bpy.context.scene.frame_set(frame)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        triangles = fidelity_motion.body_triangles(body, depsgraph)
        depth, _deep, inside = fidelity_motion.deeper_than_goal(fidelity_motion.surface_tree(*triangles), triangles,
                                                                cloth.evaluated_positions(garment, depsgraph))
        rows[frame] = {"deeper_than_2mm": int(inside.sum()),
                       "deepest_mm": float(-depth[inside].min() * 1000) if inside.any() else 0.0}
    return rows


def largest_step(garment, start, end):
    """The largest distance (mm) a garment vertex moves from one frame to the next."""
    import bpy

    from kimono_addon.blender.examples import cloth

    largest, previous = 0.0, None
    for frame in range(start, end + 1):
        bpy.context.scene.frame_set(frame)
        co = cloth.evaluated_positions(garment, bpy.context.evaluated_depsgraph_get())
        if previous is not None:
            largest = max(largest, float(np.linalg.norm(co - previous, axis=1).max() * 1000))
        previous = co
    return largest


def frame_seconds(garment, start, end):
    """The seconds of each of the motion's first ``TIMED`` frames."""
    import bpy

    buffer = np.empty(len(garment.data.vertices) * 3)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    bpy.context.scene.frame_set(start)
    times = []
    for frame in range(start + 1, min(end, start + TIMED) + 1):
        began = time.perf_counter()
        bpy.context.scene.frame_set(frame)
        garment.evaluated_get(depsgraph).data.vertices.foreach_get("co", buffer)
        times.append(time.perf_counter() - began)
    return times


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "guard_parts.json"))
    parser.add_argument("--motions", nargs="+", default=list(guard_check.MOTIONS), choices=guard_check.MOTIONS)
    parser.add_argument("--frames", type=int, default=4, help="frames measured per motion, spread over it")
    args = parser.parse_args(argv)

    import bpy

    started = time.perf_counter()
    results = {}
    for label, garment, body, start, end in guard_check.each_motion(args.motions):
        garment.kimono.enabled = True  # driven live, as it plays
        frames = [int(round(f)) for f in np.linspace(start, end, args.frames + 1)[1:]]
        results[label] = {}
        times = {way: [] for way in WAYS}
        for way in WAYS:
            began = time.perf_counter()
            counts = setup(way, garment, body)
            setup_s = time.perf_counter() - began
            rows = depths(garment, body, frames)
            step = largest_step(garment, start, end)
            times[way] += frame_seconds(garment, start, end)
            results[label][way] = {"frames": rows, "max_vertex_step_mm": step, "candidates": int(sum(counts.values())),
                                   "parts": len(counts), "setup_seconds": round(setup_s, 1)}
            print(f"{label} {way}: {results[label][way]}", file=sys.stderr, flush=True)
            teardown(garment)
        # Timed again in the reverse order, so that a change in the machine's load over the
        # run falls on every way alike.
        for way in reversed(list(WAYS)):
            setup(way, garment, body)
            times[way] += frame_seconds(garment, start, end)
            teardown(garment)
        for way in WAYS:
            results[label][way]["frame_ms"] = float(np.median(times[way]) * 1000)
    words = sys.argv[1:] if argv is None else argv
    out = {"command": results_io.command("guard_parts_check.py", words, drop=("--out",)),
           "blender": bpy.app.version_string, "ways": WAYS, "motions": results,
           "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("| motion | way | vertex-frames deeper than 2 mm (frames with any) | deepest mm | largest vertex step mm "
          "| parts | ms a frame |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for label, ways in results.items():
        for way, r in ways.items():
            deep = [row["deeper_than_2mm"] for row in r["frames"].values()]
            print(f"| {label} | {way} | {sum(deep):,} ({np.count_nonzero(deep)} of {len(deep)}) | "
                  f"{max(row['deepest_mm'] for row in r['frames'].values()):.1f} | {r['max_vertex_step_mm']:.1f} | "
                  f"{r['parts']} | "
                  f"{r['frame_ms']:.1f} |")
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0
