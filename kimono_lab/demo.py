"""The main job: a kimono's sleeves following a T-pose -> A-pose arm motion, rendered, beside
skinning alone and Blender's cloth simulation, and the same kimono driven by motion capture.

    python scripts/demo.py [--out-dir out/demo] [--engine CYCLES] [--resolution 480x360] ...

Every step goes through the product as a user runs it: the importer (``kimono_cli.py build``,
with Automatic Regions and the body guard for the sample kimono),
``evaluate``, ``render`` (``--bvh`` for the capture clip). The sample kimono in
``assets/kimono/`` is used when it is complete, else the small built-in example garment.
Writes under one folder, which must be new or empty unless ``--overwrite`` is given:

    scene.blend            the driven scene (T -> A motion)
    evaluate.jsonl         per-frame rotations, distances, ratios and key values
    live/ live.mp4         the shape keys driven
    skinning/ skinning.mp4 skinning only
    cloth.blend, cloth/, cloth.mp4   Blender's cloth simulation of the same garment (sample kimono)
    mocap/ mocap.mp4       driven by CMU motion capture clip 01_01 (sample kimono)
    contact_sheet.png, ratios.png, mocap_contact_sheet.png, mocap_ratios.png
"""
import argparse
import json
import os
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

KIMONO = os.path.join(REPO, "assets", "kimono")
MOCAP = os.path.join(REPO, "assets", "mocap", "cmu_01_01.bvh")
CLI = os.path.join(REPO, "scripts", "kimono_cli.py")
STEPS = ("-m", "kimono_lab.demo_scene")  # the demo's own scene steps, each in a process of its own


def run(step, *args):
    """One product command in its own process, as a user runs it."""
    print(f"[demo] {step}", flush=True)
    started = time.perf_counter()
    done = subprocess.run([sys.executable, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The CLI's progress lines go through, with a step between them; Blender's chatter does not.
    shown = [line for line in (done.stdout + done.stderr).splitlines()
             if line.startswith(("render frame", "simulate frame", "bake", "retarget", "automatic", "body guard", "kimono_cli",
                                 "wrote"))]
    for index, line in enumerate(shown):
        if index % 8 == 0 or index == len(shown) - 1 or not line.startswith(("render frame", "simulate frame", "retarget")):
            print(f"    {line}", flush=True)
    if done.returncode != 0:
        sys.exit(f"[demo] {step} failed:\n{done.stderr[-3000:]}")
    print(f"[demo] {step}: {time.perf_counter() - started:.1f} s", flush=True)


def prepare_output(folder, overwrite):
    if os.path.isdir(folder) and os.listdir(folder) and not overwrite:
        sys.exit(f"[demo] {folder} is not empty: pass --overwrite to replace what the demo wrote there")
    os.makedirs(folder, exist_ok=True)


def kimono_complete():
    path = os.path.join(KIMONO, "manifest.json")
    if not (os.path.isfile(path) and os.path.isfile(os.path.join(KIMONO, "base.blend"))):
        return False
    with open(path) as handle:
        targets = json.load(handle)["targets"]
    return all(os.path.isfile(os.path.join(KIMONO, t["shape"])) for t in targets)


def build_kimono_scene(out, frames):
    scene = os.path.join(out, "scene.blend")
    run("build the scene through the importer", CLI, "build", "--garment", "Kimono",
        "--manifest", os.path.join(KIMONO, "manifest.json"), "--armature", os.path.join(KIMONO, "base.blend"),
        "--out", scene, "--overwrite", "--auto-regions", "--body-guard", "Body")
    run("animate T-pose to A-pose", *STEPS, "animate", scene, scene, "--frames", frames)
    run("place camera and lights", *STEPS, "stage", scene, scene)
    return scene


def build_example_scene(out):
    folder = os.path.join(out, "delivery")
    code = ("from kimono_lab import example_garment\n"
            "example_garment.write_example_delivery(%r)\n") % folder
    run("write the built-in example's delivery", "-c", code)
    scene = os.path.join(out, "scene.blend")
    run("build the scene through the importer", CLI, "build", "--garment", "Garment",
        "--manifest", os.path.join(folder, "manifest.json"), "--armature", os.path.join(folder, "example_rig.blend"),
        "--out", scene, "--overwrite")
    return scene


def frames_in(folder):
    return sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".png"))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out-dir", default=os.path.join(REPO, "out", "demo"))
    parser.add_argument("--engine", choices=["CYCLES", "WORKBENCH", "EEVEE"], default="CYCLES")
    parser.add_argument("--resolution", default="480x360", help="WIDTHxHEIGHT of every frame")
    parser.add_argument("--samples", type=int, default=16, help="render samples (Cycles, EEVEE)")
    parser.add_argument("--frames", type=int, default=48, help="length of the T -> A motion (24 fps)")
    parser.add_argument("--garment", choices=["auto", "kimono", "example"], default="auto",
                        help="the sample kimono, the built-in example, or the kimono when its assets are complete")
    parser.add_argument("--no-cloth", action="store_true", help="skip the cloth simulation comparison")
    parser.add_argument("--no-mocap", action="store_true", help="skip the motion capture clip")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier demo's files in --out-dir")
    args = parser.parse_args()

    started = time.perf_counter()
    out = os.path.abspath(args.out_dir)
    prepare_output(out, args.overwrite)
    kimono = args.garment == "kimono" or (args.garment == "auto" and kimono_complete())
    if args.garment == "kimono" and not kimono_complete():
        sys.exit("[demo] the sample kimono's assets are incomplete: run scripts/build_assets.py")
    print(f"[demo] garment: {'sample kimono' if kimono else 'built-in example'}; everything goes to {out}")
    scene = build_kimono_scene(out, args.frames) if kimono else build_example_scene(out)

    evaluation = os.path.join(out, "evaluate.jsonl")
    run("evaluate every frame", CLI, "evaluate", scene, "--out", evaluation)
    render = ["render", "--engine", args.engine, "--resolution", args.resolution, "--samples", str(args.samples), "--overwrite"]
    rows = []

    def render_variant(label, name, blend, *extra):
        run(f"render: {label}", CLI, *render[:1], blend, *render[1:], *extra,
            "--out-dir", os.path.join(out, name), "--mp4", os.path.join(out, f"{name}.mp4"))
        rows.append((label, frames_in(os.path.join(out, name))))

    render_variant("shape keys driven", "live", scene)
    render_variant("skinning only", "skinning", scene, "--skinning-only")
    if kimono and not args.no_cloth:
        cloth = os.path.join(out, "cloth.blend")
        run("set up Blender's cloth simulation", *STEPS, "cloth", scene, cloth)
        render_variant("cloth simulation", "cloth", cloth)

    from . import contact_sheet

    sheet = contact_sheet.contact_sheet(rows, os.path.join(out, "contact_sheet.png"), title="T-pose to A-pose, frame by frame")
    plot = contact_sheet.ratio_plot(evaluation, os.path.join(out, "ratios.png"),
                                    title="T-pose to A-pose: blend ratio of every target")
    print(f"[demo] wrote {sheet} and {plot}")

    if kimono and not args.no_mocap and os.path.isfile(MOCAP):
        mocap_eval = os.path.join(out, "mocap_evaluate.jsonl")
        clip = ["--bvh", MOCAP, "--frames", f"1:{args.frames}"]
        run("evaluate the CMU 01_01 capture", CLI, "evaluate", scene, *clip, "--out", mocap_eval)
        run("render: CMU 01_01 capture", CLI, *render[:1], scene, *render[1:], *clip,
            "--out-dir", os.path.join(out, "mocap"), "--mp4", os.path.join(out, "mocap.mp4"))
        contact_sheet.contact_sheet([("CMU 01_01, driven", frames_in(os.path.join(out, "mocap")))],
                                    os.path.join(out, "mocap_contact_sheet.png"), title="Motion capture: CMU 01_01, first 2 s")
        contact_sheet.ratio_plot(mocap_eval, os.path.join(out, "mocap_ratios.png"),
                                 title="CMU 01_01: blend ratio of every target")
    print(f"[demo] done in {time.perf_counter() - started:.0f} s; everything is in {out}")


if __name__ == "__main__":
    main()
