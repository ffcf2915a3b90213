"""How well the sample kimono's examples cover real motion: for every frame of a clip and every
driving joint, the angle between where the bone points and where it points in the joint's
nearest example (``nearest_example_deg`` of ``evaluate``):

    python scripts/coverage_report.py [--manifest M] [--bvh CLIP.bvh [--bvh-scale S] ...] [--out bench/coverage.json]

Reports, per clip, the share of joint-frames within 15 degrees of an example and the median
angle; the sample's CMU 01_01 clip by default, the sample database (assets/kimono/manifest.json)
unless ``--manifest`` names another made for the sample kimono (the reach database's
out/reach/manifest.json, which ``python scripts/build_assets.py --reach-finish``
makes).
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

from . import results as results_io

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KIMONO = os.path.join(ROOT, "assets", "kimono")
CMU_01_01 = os.path.join(ROOT, "assets", "mocap", "cmu_01_01.bvh")
WITHIN = 15.0


def clip_coverage(blend, clip, scale):
    import bpy

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.blender.pipeline import evaluate, motion, scene

    scene.open_blend(blend)
    garment = bpy.data.objects["Kimono"]
    motion.retarget_bvh(clip, scale, [garment])
    database = garment_model.database_of(garment)
    angles = {j.name: [] for j in database.joints}
    context = bpy.context
    for frame in range(context.scene.frame_start, context.scene.frame_end + 1):
        context.scene.frame_set(frame)
        record = evaluate.frame_record(garment, database, frame, context.evaluated_depsgraph_get())
        for name, joint in record["joints"].items():
            if joint["nearest_example_deg"] is not None:
                angles[name].append(joint["nearest_example_deg"])
    every = np.concatenate([np.asarray(v) for v in angles.values()])
    return {"clip": os.path.relpath(clip, ROOT) if clip.startswith(ROOT) else os.path.basename(clip),
            "frames": context.scene.frame_end - context.scene.frame_start + 1,
            "within_15_deg": round(float(np.mean(every <= WITHIN)), 4), "median_deg": round(float(np.median(every)), 2),
            "per_joint": {name: {"within_15_deg": round(float(np.mean(np.asarray(v) <= WITHIN)), 4),
                                 "median_deg": round(float(np.median(v)), 2)} for name, v in angles.items() if v}}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bvh", action="append", help="a clip (repeat for more); default: CMU 01_01")
    parser.add_argument("--bvh-scale", type=float, help="the clips' unit in metres (default: found from each clip)")
    parser.add_argument("--manifest", default=os.path.join(KIMONO, "manifest.json"),
                        help="the database, on the sample kimono (default: the sample's)")
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "coverage.json"))
    args = parser.parse_args()
    import bpy

    from kimono_addon.blender.pipeline import build, scene

    scene.ensure_registered()
    started = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as directory:
        blend = os.path.join(directory, "kimono.blend")
        build.build("Kimono", os.path.abspath(args.manifest), os.path.join(KIMONO, "base.blend"), blend, overwrite=True)
        for clip in args.bvh or [CMU_01_01]:
            rows.append(clip_coverage(blend, os.path.abspath(clip), args.bvh_scale))
            print(f"{rows[-1]['clip']}: {rows[-1]['within_15_deg']:.0%} of joint-frames within {WITHIN:.0f} degrees "
                  f"of an example, median {rows[-1]['median_deg']:.1f} degrees", file=sys.stderr)
    manifest = os.path.relpath(os.path.abspath(args.manifest), ROOT)
    command = "python scripts/coverage_report.py" + "".join(f" --bvh {row['clip']}" for row in rows if args.bvh)
    if manifest != os.path.relpath(os.path.join(KIMONO, "manifest.json"), ROOT):
        command += f" --manifest {manifest}"
    results = {"command": command, "manifest": manifest, "blender": bpy.app.version_string, "clips": rows,
               "examples": len(bpy.data.objects["Kimono"].kimono.targets), "seconds": round(time.perf_counter() - started, 1)}
    results_io.write_json(args.out, results)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    from kimono_addon.blender.process import exit_process

    exit_process(main())
