"""Seconds per example of Simulate Examples on the sample kimono, and how far its shapes are from
the committed examples of the same poses (made by the asset build, from the rest drape):

    python scripts/examples_bench.py [--quality final] [--probe ShoulderLeft_39 ...] [--out bench/examples.json]

Per probe, the example is simulated twice: from the rest drape, and from the nearest *other*
example of its joint (``--from-nearest``; the probe's own example is hidden from the search).
Error: per-vertex distance between the shape keys, in mm, over the joint's region.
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
PROBES = ("ShoulderLeft_39", "ElbowLeft_60")


def measure(probe, quality, ways=("from_rest", "from_nearest")):
    import bpy

    from kimono_addon.blender import scene_data
    from kimono_addon.blender.examples import simulate

    garment = bpy.data.objects["Kimono"]
    target = garment.kimono.targets[probe]
    joint, rotation = target.joint, tuple(target.rotation)
    keys = garment.data.shape_keys.key_blocks
    truth = scene_data.key_positions(keys[probe])
    region = scene_data.group_weights(garment, [garment.kimono.joints[joint].region])[:, 0] > 0
    body = bpy.data.objects["Body"]
    row = {"probe": probe, "joint": joint, "quality": quality}
    start = simulate.nearest_example(garment, joint, rotation, exclude={probe})  # not the probe's own example
    shapes = {}
    for way, begin in (("from_rest", None), ("from_nearest", start)):
        if way not in ways:
            continue
        started = time.perf_counter()
        seen = [0]
        shape = simulate.run(simulate.simulation(garment, joint, rotation, body, ["Pin"], quality, probe, begin),
                             lambda frame, frames: seen.__setitem__(0, frame))
        frames = seen[0]
        seconds = time.perf_counter() - started
        shapes[way] = shape
        error = np.sqrt(((shape - truth) ** 2).sum(1))[region] * 1000.0
        row[way] = {"seconds": round(seconds, 1), "frames": frames, "start": begin[0] if begin else "rest",
                    "error_mm": {"mean": round(float(error.mean()), 2), "p95": round(float(np.percentile(error, 95)), 2),
                                 "max": round(float(error.max()), 2)}}
        print(f"{probe} {way}: {seconds:.1f} s, {frames} frames, vs the committed example {error.mean():.2f} mm mean, "
              f"{error.max():.1f} mm max", file=sys.stderr, flush=True)
    if len(shapes) == 2:
        between = np.sqrt(((shapes["from_rest"] - shapes["from_nearest"]) ** 2).sum(1))[region] * 1000.0
        row["from_nearest_vs_from_rest_mm"] = {"mean": round(float(between.mean()), 2), "max": round(float(between.max()), 2)}
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quality", choices=["draft", "final"], default="final")
    parser.add_argument("--probe", action="append", help=f"committed examples to simulate again (default {', '.join(PROBES)})")
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "examples.json"))
    parser.add_argument("--ways", default="from_rest,from_nearest", help="which ways to run, separated by commas")
    args = parser.parse_args()
    import bpy

    from kimono_addon.blender.pipeline import build, scene

    scene.ensure_registered()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as directory:
        blend = os.path.join(directory, "kimono.blend")
        build.build("Kimono", os.path.join(KIMONO, "manifest.json"), os.path.join(KIMONO, "base.blend"), blend, overwrite=True)
        rows = [measure(probe, args.quality, args.ways.split(",")) for probe in (args.probe or PROBES)]
    results = {"command": "python scripts/examples_bench.py " + " ".join(a for a in sys.argv[1:] if not a.startswith("--out")),
               "blender": bpy.app.version_string, "cpus": os.cpu_count(), "probes": rows,
               "seconds": round(time.perf_counter() - started, 1)}
    results_io.write_json(args.out, results)
    print(f"wrote {args.out} in {results['seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    from kimono_addon.blender import cli

    cli.exit_process(main())
