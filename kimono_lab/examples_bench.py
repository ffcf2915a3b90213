"""Seconds per example of Simulate Examples on the sample kimono, and how far its shapes are from
the committed examples of the same poses (made by the asset build, from the rest drape):

    python scripts/examples_bench.py [--quality final] [--probe ShoulderLeft_39 ...] [--out bench/examples.json]
    python scripts/examples_bench.py --probe ShoulderLeft_39 --variants default,substeps=6,air_damping=20

Per probe, the example is simulated twice as Simulate Examples does (the joint's part as cloth):
from the rest drape, and from the nearest *other* example of its joint (``--from-nearest``; the
probe's own example is hidden from the search).
Error: per-vertex distance between the shape keys, in mm, over the joint's region.

``--variants``: instead, the probe is simulated from rest once held ``--reference-hold`` frames
with no early stop (the settled reference), then once per variant of the preset, each a
``+``-joined list of ``name=value`` over the preset's numbers (``substeps``, ``move_frames``,
``settle_mm``...) and the silk's (``air_damping``, ``mass``...), ``default`` for none, or
``coarse=N``: the cloth on a copy of the garment un-subdivided N times (``coarse_cloth``, a
what-if; ``coarse_mass=N`` scales its mass alone, not its stiffness), ``margin=M``: the cloth on
the joint's region and M metres around it (as Simulate Examples does by default; without it,
or with ``margin=whole``, the whole garment); each is timed and measured against the reference,
which is simulated on the whole garment, and the variants after the first on the whole garment
also against that one.
"""
import argparse
import contextlib
import copy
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
                    "error_mm": _stats(error)}
        print(f"{probe} {way}: {seconds:.1f} s, {frames} frames, vs the committed example {error.mean():.2f} mm mean, "
              f"{error.max():.1f} mm max", file=sys.stderr, flush=True)
    if len(shapes) == 2:
        between = np.sqrt(((shapes["from_rest"] - shapes["from_nearest"]) ** 2).sum(1))[region] * 1000.0
        row["from_nearest_vs_from_rest_mm"] = {"mean": round(float(between.mean()), 2), "max": round(float(between.max()), 2)}
    return row


def _stats(error):
    return {"mean": round(float(error.mean()), 2), "p95": round(float(np.percentile(error, 95)), 2),
            "max": round(float(error.max()), 2)}


@contextlib.contextmanager
def varied(quality, spec):
    """The preset ``quality`` and the silk changed by ``spec`` (see the module), put back after."""
    from kimono_addon.blender.examples import cloth

    from . import silk as silk_io

    preset, silk = cloth.QUALITY[quality], dict(cloth.CLOTH)
    changed, new_silk = copy.copy(preset), dict(silk)
    for part in ([] if spec == "default" else spec.split("+")):
        name, _, value = part.partition("=")
        if hasattr(changed, name):
            setattr(changed, name, type(getattr(changed, name))(float(value)))
        elif name in silk:
            new_silk[name] = float(value)
        else:
            raise SystemExit(f"examples_bench: no preset or silk setting {name!r} in variant {spec!r}")
    with silk_io.changed(new_silk, quality, changed):
        yield


def measure_variants(probe, quality, variants, reference_hold):
    """The probe from rest, settled for ``reference_hold`` frames, then each variant against it."""
    import bpy

    from kimono_addon.blender import scene_data
    from kimono_addon.blender.examples import simulate

    garment, body = bpy.data.objects["Kimono"], bpy.data.objects["Body"]
    target = garment.kimono.targets[probe]
    region = scene_data.group_weights(garment, [garment.kimono.joints[target.joint].region])[:, 0] > 0

    def simulated(coarse=0, stiffness=True, margin=None):
        started, seen = time.perf_counter(), [0]
        args = (garment, target.joint, tuple(target.rotation), body, ["Pin"], quality, probe)
        if coarse:
            from . import coarse_cloth

            steps = coarse_cloth.simulation(*args, iterations=coarse, stiffness=stiffness)
        else:
            steps = simulate.simulation(*args, margin=margin)
        shape = simulate.run(steps, lambda frame, frames: seen.__setitem__(0, frame))
        return shape, {"seconds": round(time.perf_counter() - started, 1), "frames": seen[0]}

    hold = f"hold_frames={reference_hold}+min_hold_frames={reference_hold}"
    with varied(quality, hold):
        reference, row = simulated()
    rows = [dict(probe=probe, variant="reference: " + hold, **row)]
    print(f"{probe} reference: {row['seconds']:.1f} s, {row['frames']} frames", file=sys.stderr, flush=True)
    whole = None  # the first variant's shape on the whole garment: the add-on's own from-rest simulation
    for spec in variants:
        parts = spec.split("+")
        coarse = [(p.partition("=")[0], int(p.partition("=")[2])) for p in parts if p.startswith("coarse")]
        margins = [p.partition("=")[2] for p in parts if p.startswith("margin=")]
        margin = None if not margins or margins[0] == "whole" else float(margins[0])
        preset = "+".join(p for p in parts if not p.startswith(("coarse", "margin="))) or "default"
        with varied(quality, preset):
            shape, row = simulated(coarse[0][1], coarse[0][0] == "coarse") if coarse else simulated(margin=margin)
        error = np.sqrt(((shape - reference) ** 2).sum(1))[region] * 1000.0
        row["vs_reference_mm"] = _stats(error)
        if margin is None and not coarse and whole is None:
            whole = shape
        elif whole is not None:
            row["vs_whole_mm"] = _stats(np.sqrt(((shape - whole) ** 2).sum(1))[region] * 1000.0)
        rows.append(dict(probe=probe, variant=spec, **row))
        print(f"{probe} {spec}: {row['seconds']:.1f} s, {row['frames']} frames, vs the reference "
              f"{error.mean():.2f} mm mean, {error.max():.1f} mm max", file=sys.stderr, flush=True)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quality", choices=["draft", "final"], default="final")
    parser.add_argument("--probe", action="append", help=f"committed examples to simulate again (default {', '.join(PROBES)})")
    parser.add_argument("--out", help="default bench/examples.json, with --variants bench/examples_variants.json")
    parser.add_argument("--ways", default="from_rest,from_nearest", help="which ways to run, separated by commas")
    parser.add_argument("--variants", help="variants of the preset against a settled reference (see above)")
    parser.add_argument("--reference-hold", type=int, default=144, help="with --variants: the reference's hold frames")
    args = parser.parse_args()
    args.out = args.out or os.path.join(ROOT, "bench", "examples_variants.json" if args.variants else "examples.json")
    import bpy

    from kimono_addon.blender.pipeline import build, scene

    scene.ensure_registered()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as directory:
        blend = os.path.join(directory, "kimono.blend")
        build.build("Kimono", os.path.join(KIMONO, "manifest.json"), os.path.join(KIMONO, "base.blend"), blend, overwrite=True)
        if args.variants:
            rows = [row for probe in (args.probe or PROBES)
                    for row in measure_variants(probe, args.quality, args.variants.split(","), args.reference_hold)]
        else:
            rows = [measure(probe, args.quality, args.ways.split(",")) for probe in (args.probe or PROBES)]
    results = {"command": " ".join(["python scripts/examples_bench.py"] + sys.argv[1:]),
               "blender": bpy.app.version_string, "cpus": os.cpu_count(), "variants" if args.variants else "probes": rows,
               "seconds": round(time.perf_counter() - started, 1)}
    results_io.write_json(args.out, results)
    print(f"wrote {args.out} in {results['seconds']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    from kimono_addon.blender.process import exit_process

    exit_process(main())
