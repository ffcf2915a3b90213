"""The web viewer measured on the sample kimono driven by CMU 01_01 (what `make web` serves):
headless Chromium steps through every frame, the runtime's live weights are compared with
Blender's `evaluate`, its cost per frame and the page's frame rate (software GL) are taken, and
a screenshot goes to docs/web_viewer.png:

    python scripts/web_check.py [--out bench/web.json]
"""
import argparse
import functools
import http.server
import json
import os
import subprocess
import sys
import threading

from . import results as results_io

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
    args = parser.parse_args()
    work = os.path.join(ROOT, "out", "web")
    os.makedirs(work, exist_ok=True)
    blend, glb, evaluated = (os.path.join(work, n) for n in ("kimono.blend", "kimono.glb", "evaluate.jsonl"))
    motion = ("--bvh", CLIP, "--bvh-scale", "0.056")
    _run("build", "--garment", "Kimono", "--manifest", os.path.join(KIMONO, "manifest.json"), "--armature",
         os.path.join(KIMONO, "base.blend"), "--out", blend, "--overwrite")
    _run("export-gltf", blend, *motion, "--out", glb, "--overwrite")
    _run("evaluate", blend, *motion, "--out", evaluated, "--overwrite")

    class Handler(http.server.SimpleHTTPRequestHandler):
        def translate_path(self, path):
            return glb if path.split("?")[0] == "/kimono.glb" else super().translate_path(path)

        def log_message(self, *a):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=WEB))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/index.html?paused=1"
        done = subprocess.run(["node", os.path.join(ROOT, "tests", "web", "browser_check.mjs"), url, evaluated, args.shot],
                              capture_output=True, text=True, timeout=1800)
    finally:
        server.shutdown()
    if done.returncode:
        sys.exit(done.stderr[-2000:])
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    summary.update(command="python scripts/web_check.py", glb_bytes=os.path.getsize(glb), viewport="960x640",
                   browser="Debian chromium, headless, SwiftShader (software GL)")
    results_io.write_json(args.out, summary)
    print(json.dumps(summary, indent=1))
    return 0
