"""How many of the garment vertices inside the posed body the rest-body test (``guard_unskin``)
finds, on the sample kimono: the what-if behind a guard bound to the bones.

    python scripts/guard_unskin_check.py [--out bench/guard_unskin.json] [--frames 4]
                                         [--iterations 10] [--damping 0.5]
                                         [--motions t_to_a cmu_01_01 arm_range]

The motions are those of ``guard_check`` (T -> A, CMU 01_01, the arms across their range),
the garment driven live in mode ``paper``, no guard. On ``--frames`` frames spread over each
motion, the truth is the vertices deeper than 2 mm in the posed body (rays, then the exact
winding number, as ``guard_check`` counts them). The test runs from two kinds of start: the
garment vertex's own skinning weights alone, and one start per bone that has skin of its own
(the bone that weighs most somewhere on the body) with them. The nearest point of the rest body
is an exact BVH search here: the test's best case, before any distance field's error. It is
analysis, seconds a frame in Python; nothing here is timed.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from . import fidelity_motion, guard_check, guard_unskin
from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REACH = 0.12  # metres: vertices farther from the posed body are outside it (the deepest is ~0.1)


def rest_body(body, bones):
    """The body at rest: vertices, triangles, weights per bone (normalised) and a BVH."""
    from kimono_addon.blender import scene_data

    vertices, triangles = fidelity_motion.mesh_triangles(body.data)
    weights = scene_data.group_weights(body, bones)
    weights /= np.maximum(weights.sum(axis=1, keepdims=True), 1e-12)
    return vertices, triangles, weights, fidelity_motion.surface_tree(vertices, triangles)


def nearest_of(tree):
    """``guard_unskin``'s ``nearest`` over a BVH (a loop: analysis only)."""
    from mathutils import Vector

    def nearest(points):
        near, normal, face = np.empty_like(points), np.empty_like(points), np.empty(len(points), dtype=np.int64)
        for i, p in enumerate(points):
            location, n, index, _ = tree.find_nearest(Vector(p))
            near[i], normal[i], face[i] = location, n, index
        return near, normal, face
    return nearest


def measure_frame(garment, body, arm, bones, rest, own, starts_of, iterations=guard_unskin.ITERATIONS,
                  damping=guard_unskin.DAMPING):
    """One frame: the truth and what the test finds. ``own``: the garment's weights per bone."""
    import bpy

    from kimono_addon.blender.examples import cloth
    from kimono_addon.core import skinning

    vertices, triangles, body_weights, rest_tree = rest
    depsgraph = bpy.context.evaluated_depsgraph_get()
    garment_to_body = np.array(body.matrix_world.inverted() @ garment.matrix_world)
    points = cloth.evaluated_positions(garment, depsgraph) @ garment_to_body[:3, :3].T + garment_to_body[:3, 3]
    posed = fidelity_motion.body_triangles(body, depsgraph)
    tree = fidelity_motion.surface_tree(*posed)
    near, _, _ = nearest_of(tree)(points)
    candidates = np.flatnonzero(np.linalg.norm(points - near, axis=1) < REACH)
    depth, _, deep = fidelity_motion.deeper_than_goal(tree, posed, points[candidates])
    rest_matrices = np.array([np.array(arm.data.bones[b].matrix_local) for b in bones])
    pose = np.array([np.array(arm.pose.bones[b].matrix) for b in bones])
    deform = skinning.deform_matrices(rest_matrices, pose, np.array(arm.matrix_world.inverted() @ body.matrix_world))

    def weights_at(face, at):
        return guard_unskin.barycentric_weights(vertices, triangles, body_weights, face, at)

    found, hits, unsettled = guard_unskin.inside(points[candidates], starts_of(candidates), deform, nearest_of(rest_tree),
                                                 weights_at, iterations, damping)
    missed = deep & ~found
    return {"deeper_than_2mm": int(deep.sum()), "found": int((found & deep).sum()),
            "found_by_own_weights": int((hits[0] & deep).sum()), "missed": int(missed.sum()),
            "missed_deeper_than_10mm": int((missed & (depth < -0.01)).sum()),
            "missed_unsettled": int((missed & unsettled).sum()),
            "deepest_missed_mm": float(-depth[missed].min() * 1000) if missed.any() else 0.0,
            "found_outside": int((found & (depth > 0)).sum()),
            "missed_by_garment_bone": _by_bone(own[candidates[missed]], bones)}


def _by_bone(weights, bones):
    """How many of the garment vertices whose ``weights`` are given each bone weighs most on."""
    names, counts = np.unique(np.array(bones)[weights.argmax(axis=1)], return_counts=True) if len(weights) else ([], [])
    return {str(n): int(c) for n, c in zip(names, counts)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "guard_unskin.json"))
    parser.add_argument("--motions", nargs="+", default=list(guard_check.MOTIONS), choices=guard_check.MOTIONS)
    parser.add_argument("--frames", type=int, default=4, help="frames measured per motion, spread over it")
    parser.add_argument("--iterations", type=int, default=guard_unskin.ITERATIONS, help="steps of the fixed point")
    parser.add_argument("--damping", type=float, default=guard_unskin.DAMPING,
                        help="how far each step moves the weights to those read (1: all the way)")
    args = parser.parse_args(argv)

    import bpy

    from kimono_addon.blender import scene_data

    started = time.perf_counter()
    results = {}
    for label, garment, body, start, end in guard_check.each_motion(args.motions):
        garment.kimono.enabled = True  # driven live, as it plays
        arm = garment.kimono.armature
        bones = [b.name for b in arm.data.bones if b.use_deform]
        rest = rest_body(body, bones)
        own = scene_data.group_weights(garment, bones)
        skin_bones = [i for i in range(len(bones)) if rest[2][:, i].max() > 0.5]

        def starts_of(candidates):
            return [own[candidates]] + guard_unskin.bone_starts(len(candidates), len(bones), skin_bones)

        frames = [int(round(f)) for f in np.linspace(start, end, args.frames + 1)[1:]]
        rows = {}
        for frame in frames:
            bpy.context.scene.frame_set(frame)
            rows[frame] = measure_frame(garment, body, arm, bones, rest, own, starts_of, args.iterations,
                                       args.damping)
            print(f"{label} frame {frame}: {rows[frame]}", file=sys.stderr, flush=True)
        results[label] = {"frames": rows, "starts": 1 + len(skin_bones)}
    words = sys.argv[1:] if argv is None else argv
    out = {"command": results_io.command("guard_unskin_check.py", words, drop=("--out",)),
           "blender": bpy.app.version_string, "iterations": args.iterations, "damping": args.damping,
           "motions": results,
           "seconds": round(time.perf_counter() - started, 1)}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("| motion | frame | deeper than 2 mm | found (own weights alone) | missed (deeper than 10 mm; unsettled) "
          "| deepest missed mm | found but outside |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for label, res in results.items():
        for frame, r in res["frames"].items():
            print(f"| {label} | {frame} | {r['deeper_than_2mm']:,} | {r['found']:,} ({r['found_by_own_weights']:,}) | "
                  f"{r['missed']:,} ({r['missed_deeper_than_10mm']:,}; {r['missed_unsettled']:,}) | "
                  f"{r['deepest_missed_mm']:.1f} | {r['found_outside']:,} |")
    print(f"wrote {args.out} in {out['seconds']} s")
    return 0
