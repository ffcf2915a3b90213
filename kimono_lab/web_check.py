"""The web viewer measured on the sample kimono driven by CMU 01_01 (what `make web` serves: the
sample built with Automatic Regions): headless Chromium loads the page from the viewer's own
server, steps through every frame, the runtime's live weights are compared with Blender's
`evaluate`, its cost per frame and the page's frame rate (software GL) are taken, and a
screenshot at a frame showing the character's front goes to docs/web_viewer.png:

    python scripts/web_check.py [--out bench/web.json]
"""
import argparse
import json
import os
import subprocess
import sys

from . import results as results_io
from . import web_server

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WEB = os.path.join(ROOT, "web")
KIMONO = os.path.join(ROOT, "assets", "kimono")
CLIP = os.path.join(ROOT, "assets", "mocap", "cmu_01_01.bvh")
CLI = os.path.join(ROOT, "scripts", "kimono_cli.py")


def _run(*args):
    done = subprocess.run([sys.executable, CLI, *args], capture_output=True, text=True)
    if done.returncode:
        sys.exit(done.stderr.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=os.path.join(ROOT, "bench", "web.json"))
    parser.add_argument("--shot", default=os.path.join(ROOT, "docs", "web_viewer.png"))
    parser.add_argument("--shot-frame", type=int, default=145,
                        help="the frame of the screenshot, counted from 1 as the viewer shows it (default 145: CMU 01_01 "
                        "seen from the front, the arms raised); it must show the character's front")
    args = parser.parse_args()
    work = os.path.join(ROOT, "out", "web")
    os.makedirs(work, exist_ok=True)
    blend, glb, evaluated = (os.path.join(work, n) for n in ("kimono.blend", "kimono.glb", "evaluate.jsonl"))
    motion = ("--bvh", CLIP, "--bvh-scale", "0.056")
    _run("build", "--garment", "Kimono", "--manifest", os.path.join(KIMONO, "manifest.json"), "--armature",
         os.path.join(KIMONO, "base.blend"), "--out", blend, "--overwrite", "--auto-regions")
    _run("export-gltf", blend, *motion, "--out", glb, "--overwrite")
    _run("evaluate", blend, *motion, "--out", evaluated, "--overwrite")
    shot = os.path.join(work, "web_viewer.partial.png")  # renamed onto --shot once the check has passed
    with web_server.serve({"out": work}) as base:
        done = subprocess.run(["node", os.path.join(ROOT, "tests", "web", "browser_check.mjs"),
                               f"{base}index.html?file=/out/kimono.glb&paused=1", evaluated, shot, str(args.shot_frame)],
                              capture_output=True, text=True, timeout=1800)
    if done.returncode:
        sys.exit(done.stderr[-2000:])
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    if summary["errors"] or not summary["front_shot_frame"] > 0.5:
        sys.exit(f"the page logged errors or frame {args.shot_frame} does not show the front: {json.dumps(summary)}")
    os.replace(shot, args.shot)
    summary.update(command="python scripts/web_check.py", glb_bytes=os.path.getsize(glb), viewport="960x640",
                   browser="Debian chromium, headless, SwiftShader (software GL)")
    results_io.write_json(args.out, summary)
    print(json.dumps(summary, indent=1))
    return 0
