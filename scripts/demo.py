"""The main job: a garment's sleeves following a T-pose -> A-pose arm motion, rendered.

    python scripts/demo.py [--out-dir out/demo] [--engine CYCLES] [--resolution 480x360] ...

Every step goes through the product as a user would run it: the importer (via
``kimono_cli.py build``), ``evaluate``, ``render``. Writes under one folder, which must be new
or empty unless ``--overwrite`` is given:

    delivery/        the example's posed target OBJs, manifest and rig (.blend)
    scene.blend      the driven scene
    evaluate.jsonl   per-frame rotations, distances, ratios and key values
    live/ live.mp4   frames with the shape keys driven
    skinning/ skinning.mp4   the same motion with skinning only
    contact_sheet.png, ratios.png
"""
import argparse
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path[:0] = [REPO, HERE]


def run(step, *args):
    """One product command in its own process, as a user runs it."""
    print(f"[demo] {step}", flush=True)
    started = time.perf_counter()
    done = subprocess.run([sys.executable, *map(str, args)], stderr=subprocess.PIPE, text=True)
    # Progress lines from the CLI go through; Blender's shutdown chatter does not.
    for line in done.stderr.splitlines():
        if line.startswith(("render frame", "bake", "retarget", "kimono_cli", "wrote")):
            print(f"    {line}", flush=True)
    if done.returncode != 0:
        sys.exit(f"[demo] {step} failed:\n{done.stderr[-3000:]}")
    print(f"[demo] {step}: {time.perf_counter() - started:.1f} s", flush=True)


def prepare_output(folder, overwrite):
    if os.path.isdir(folder) and os.listdir(folder) and not overwrite:
        sys.exit(f"[demo] {folder} is not empty: pass --overwrite to replace what the demo wrote there")
    os.makedirs(folder, exist_ok=True)


def write_delivery(folder):
    """The built-in example garment, delivered as OBJ targets + manifest + rig .blend."""
    code = ("import sys; sys.path[:0] = [%r, %r]\n"
            "import example_garment\n"
            "example_garment.write_example_delivery(%r)\n") % (REPO, HERE, folder)
    run("write the example delivery", "-c", code)
    return os.path.join(folder, "manifest.json"), os.path.join(folder, "example_rig.blend")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out-dir", default=os.path.join(REPO, "out", "demo"))
    parser.add_argument("--engine", choices=["CYCLES", "WORKBENCH", "EEVEE"], default="CYCLES")
    parser.add_argument("--resolution", default="480x360", help="WIDTHxHEIGHT of every frame")
    parser.add_argument("--samples", type=int, default=16, help="render samples (Cycles, EEVEE)")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier demo's files in --out-dir")
    args = parser.parse_args()

    started = time.perf_counter()
    out = os.path.abspath(args.out_dir)
    prepare_output(out, args.overwrite)
    cli = os.path.join(HERE, "kimono_cli.py")
    manifest, rig = write_delivery(os.path.join(out, "delivery"))
    scene = os.path.join(out, "scene.blend")
    run("build the scene through the importer", cli, "build", "--garment", "Garment", "--manifest", manifest,
        "--armature", rig, "--out", scene, "--overwrite")
    evaluation = os.path.join(out, "evaluate.jsonl")
    run("evaluate every frame", cli, "evaluate", scene, "--out", evaluation)
    render = [cli, "render", scene, "--engine", args.engine, "--resolution", args.resolution,
              "--samples", str(args.samples), "--overwrite"]
    run("render with the shape keys driven", *render, "--out-dir", os.path.join(out, "live"),
        "--mp4", os.path.join(out, "live.mp4"))
    run("render with skinning only", *render, "--skinning-only", "--out-dir", os.path.join(out, "skinning"),
        "--mp4", os.path.join(out, "skinning.mp4"))

    import contact_sheet

    frames = {name: sorted(os.path.join(out, name, f) for f in os.listdir(os.path.join(out, name)) if f.endswith(".png"))
              for name in ("live", "skinning")}
    sheet = contact_sheet.contact_sheet([("shape keys driven", frames["live"]), ("skinning only", frames["skinning"])],
                                        os.path.join(out, "contact_sheet.png"), title="T-pose to A-pose, frame by frame")
    plot = contact_sheet.ratio_plot(evaluation, os.path.join(out, "ratios.png"))
    print(f"[demo] wrote {sheet} and {plot}")
    print(f"[demo] done in {time.perf_counter() - started:.0f} s; everything is in {out}")


if __name__ == "__main__":
    main()
