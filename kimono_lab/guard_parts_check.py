"""The body guard searched part by part (``guard_parts``) on the sample kimono: how deep the
garment still goes into the body, and what a frame costs.

    python scripts/guard_parts_check.py [--out bench/guard_parts.json] [--frames 4] [--poses 32]
                                        [--motions t_to_a cmu_01_01 arm_range]

The motions are those of ``guard_check`` (T -> A, CMU 01_01, the arms across their range),
the garment driven live in mode ``paper``. Ways: ``none`` (no guard); ``points`` and
``surface``, every garment vertex searched in every part, by the part's nearest vertex or its
nearest surface point (the approach's best case); ``sampled``, by the nearest surface point
for the candidates found in ``--poses`` random poses (``guard_parts.sampled_poses``, seeded),
none of them the motions'. On ``--frames`` frames spread over each motion, the garment
vertices deeper than 2 mm inside the posed body (rays, then the exact winding number, as
``guard_check`` counts them) and the deepest. Then the median time of a frame (``frame_set``
and the garment evaluated, the body shown) over the motion's first ``TIMED`` frames, one way
after the other: a benchmark, so run it on an otherwise idle machine.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from . import fidelity_motion, guard_check, guard_parts
from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WAYS = ("none", "points", "surface", "sampled")
TIMED = 24


def setup(way, garment, body, poses):
    """``way``'s guard on ``garment`` (none for ``none``); the candidates per part."""
    if way == "none":
        return {}
    _modifier, counts = guard_parts.add(garment, body, surface=way != "points",
                                        poses=poses if way == "sampled" else None)
    return counts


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


def frame_ms(garment, start, end):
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
    return float(np.median(times) * 1000)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "guard_parts.json"))
    parser.add_argument("--motions", nargs="+", default=list(guard_check.MOTIONS), choices=guard_check.MOTIONS)
    parser.add_argument("--frames", type=int, default=4, help="frames measured per motion, spread over it")
    parser.add_argument("--poses", type=int, default=32, help="sampled poses the candidates are found in")
    args = parser.parse_args(argv)

    import bpy

    started = time.perf_counter()
    results = {}
    for label, garment, body, start, end in guard_check.each_motion(args.motions):
        garment.kimono.enabled = True  # driven live, as it plays
        frames = [int(round(f)) for f in np.linspace(start, end, args.frames + 1)[1:]]
        results[label] = {}
        for way in WAYS:
            began = time.perf_counter()
            counts = setup(way, garment, body, args.poses)
            setup_s = time.perf_counter() - began
            rows = depths(garment, body, frames)
            results[label][way] = {"frames": rows, "candidates": int(sum(counts.values())), "parts": len(counts),
                                   "setup_seconds": round(setup_s, 1), "frame_ms": frame_ms(garment, start, end)}
            print(f"{label} {way}: {results[label][way]}", file=sys.stderr, flush=True)
            guard_parts.remove(garment, body)
    words = sys.argv[1:] if argv is None else argv
    out = {"command": results_io.command("guard_parts_check.py", words, drop=("--out",)),
           "blender": bpy.app.version_string, "poses": args.poses, "motions": results,
           "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("| motion | way | vertex-frames deeper than 2 mm (frames with any) | deepest mm | candidates | ms a frame |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for label, ways in results.items():
        for way, r in ways.items():
            deep = [row["deeper_than_2mm"] for row in r["frames"].values()]
            print(f"| {label} | {way} | {sum(deep):,} ({np.count_nonzero(deep)} of {len(deep)}) | "
                  f"{max(row['deepest_mm'] for row in r['frames'].values()):.1f} | {r['candidates']:,} | "
                  f"{r['frame_ms']:.1f} |")
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0
