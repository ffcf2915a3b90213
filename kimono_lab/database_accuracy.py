"""How near a database of the sample kimono's comes to cloth-simulated shapes it has not seen, in
every mode: the reach database beside the sample's T -> A one.

    python scripts/database_accuracy.py [--manifest M ...] [--out bench/database_accuracy.json]

For each manifest (default: the sample's, ``assets/kimono/manifest.json``, and the reach
database's, ``out/reach/manifest.json``, which ``python scripts/build_assets.py
--reach-finish`` makes), the kimono is built from it and posed at every pose of
``validation.json`` (the T -> A set) and of ``validation_real.json`` (frames of real capture)
whose shape is there, and at the rest T-pose; at each the ratios of every way are blended from
the evaluated garment's columns (``accuracy.Scene``, as ``scripts/accuracy.py`` does) and
measured against the simulated shape, per vertex, over the sleeves (the joints' regions) and the
whole garment. Ways: ``skinning`` (every key 0), ``nearest`` (each joint's nearest example
alone), ``paper``, ``smooth`` and ``fitted`` (Shepard power 2), each with the manifest's own
distances and fallback, and ``<mode>_swing_twist`` with every joint's distance ``swing_twist``
at ``accuracy.SWING_TWIST_WEIGHT`` (the reach database's own). The leave-one-out set and the
fits of ``scripts/accuracy.py`` are left out: with 130 examples they would hold every pose's
columns in memory.
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

from . import results as results_io

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.join(REPO, "assets", "kimono")
MANIFESTS = (os.path.join(ASSETS, "manifest.json"), os.path.join(REPO, "out", "reach", "manifest.json"))
MODES = ("paper", "smooth", "fitted")


def cases():
    """(set, name, {bone: wxyz}, truth (V, 3)) of every validation pose whose shape is there, the
    rest T-pose first; and the names of those missing."""
    from .accuracy import read_truth

    out, missing = [], []
    validation = json.load(open(os.path.join(ASSETS, "validation.json")))
    out.append(("t_pose", "T_rest", {}, read_truth(os.path.join(ASSETS, validation["rest_shape"]))))
    for set_name, listing in (("validation", "validation.json"), ("real", "validation_real.json")):
        path = os.path.join(ASSETS, listing)
        for pose in json.load(open(path))["poses"] if os.path.isfile(path) else []:
            shape = os.path.join(ASSETS, pose["shape"])
            if not os.path.isfile(shape):
                missing.append(pose["name"])
                continue
            out.append((set_name, pose["name"], {b: tuple(r["quaternion"]) for b, r in pose["pose"].items()},
                        read_truth(shape)))
    return out, missing


def ways_of(database):
    """{way: Database} of ``database`` (the manifest's joints and targets)."""
    from kimono_addon.core.database import Database

    from . import fits
    from .accuracy import SWING_TWIST_WEIGHT

    out = {}
    for mode in MODES:
        out[mode] = Database(database.joints, database.targets, mode, database.fallback)
        out[f"{mode}_swing_twist"] = fits.with_swing_twist(out[mode], SWING_TWIST_WEIGHT)
    out["nearest"] = fits.nearest_only(out["paper"])
    out["nearest_swing_twist"] = fits.nearest_only(out["paper_swing_twist"])
    return out


def measure(manifest, poses):
    """Per set and way, the pooled sleeve and garment error of ``manifest``'s database at ``poses``."""
    import bpy

    from kimono_addon.blender import garment as garment_model
    from kimono_addon.core import fidelity

    from . import fits
    from .accuracy import Scene, build_scene, joint_rotations, sleeves_of

    with tempfile.TemporaryDirectory() as directory:
        bpy.ops.wm.open_mainfile(filepath=build_scene(directory, manifest))
    scene = Scene()
    database = garment_model.database_of(scene.garment)
    sleeves = sleeves_of(scene.rest_space(database)[2])
    ways = ways_of(database)
    errors, per_pose = {}, []
    for set_name, name, bones, truth in poses:
        scene.pose(bones)
        base, columns = scene.columns(database)
        rotations = joint_rotations(database, bones)
        row = {"set": set_name, "pose": name, "sleeves_mean_mm": {}}
        for way in ("skinning",) + tuple(ways):
            ratios = np.zeros(len(database.targets)) if way == "skinning" else ways[way].evaluate(rotations).ratios
            error = fidelity.vertex_errors(fidelity.blend(base, columns, ratios), truth)
            errors.setdefault(set_name, {}).setdefault(way, []).append(error)
            row["sleeves_mean_mm"][way] = round(float(np.mean(error[sleeves])) * 1000.0, 2)
        per_pose.append(row)
        print(f"{os.path.relpath(manifest, REPO)} {set_name:10s} {name:12s} " + " ".join(
            f"{w}={v:.1f}" for w, v in row["sleeves_mean_mm"].items()), file=sys.stderr, flush=True)
    summary = {s: {w: {"sleeves": fits.pooled_stats(e, sleeves), "garment": fits.pooled_stats(e)} for w, e in by_way.items()}
               for s, by_way in errors.items()}
    return dict(manifest=os.path.relpath(manifest, REPO), targets=len(database.targets),
                sleeve_vertices=int(sleeves.sum()), summary=summary, per_pose=per_pose)


def table(result):
    """Markdown: per manifest and set, each way's sleeve mean / p95 (mm)."""
    lines = []
    for db in result["databases"]:
        sets = [s for s in ("t_pose", "validation", "real") if s in db["summary"]]
        lines.append(f"\n{db['manifest']} ({db['targets']} examples)\n")
        lines.append("| way | " + " | ".join(f"{s} sleeves mean / p95 mm" for s in sets) + " |")
        lines.append("| --- |" + " ---: |" * len(sets))
        for way in db["summary"][sets[0]]:
            cells = [f"{db['summary'][s][way]['sleeves']['mean']:.1f} / {db['summary'][s][way]['sleeves']['p95']:.1f}"
                     for s in sets]
            lines.append(f"| {way} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--manifest", action="append", help="a database of the sample kimono (repeat for more); "
                        "default: the sample's and the reach database's")
    parser.add_argument("--out", default=os.path.join(REPO, "bench", "database_accuracy.json"))
    args = parser.parse_args(argv)
    manifests = [os.path.abspath(m) for m in args.manifest or MANIFESTS]
    absent = [m for m in manifests if not os.path.isfile(m)]
    if absent:
        print(f"database_accuracy: no manifest {os.path.relpath(absent[0], REPO)} (the reach database's is made by "
              "python scripts/build_assets.py --reach-finish)", file=sys.stderr)
        return 2
    import bpy

    from kimono_addon.blender.pipeline import scene

    scene.ensure_registered()
    started = time.perf_counter()
    poses, missing = cases()
    result = dict(command=results_io.command("database_accuracy.py", sys.argv[1:] if argv is None else argv, drop=("--out",)),
        blender=bpy.app.version_string, units="mm, per-vertex distance on the evaluated garment",
        missing_validation_shapes=missing, databases=[measure(m, poses) for m in manifests])
    result["seconds"] = round(time.perf_counter() - started, 1)
    results_io.write_json(args.out, result)
    print(table(result))
    print(f"wrote {os.path.relpath(args.out, REPO)} in {result['seconds']} s", file=sys.stderr)
    return 0
