"""The web viewer in a real browser: headless Chromium loads the page with a glTF the add-on
exported (the example garment on CMU 01_01), steps through every frame, and the runtime's live
weights equal Blender's ``evaluate`` on each (the baked ones its key values)."""
import functools
import http.server
import json
import os
import shutil
import subprocess
import threading

import pytest
from test_cli import CMU_01_01, REPO, cli, delivery, scene  # noqa: F401 (fixtures)

WEB = os.path.join(REPO, "web")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def _needs(path, what):
    if not os.path.exists(path):
        if os.environ.get("CI"):
            pytest.fail(f"{path} is missing: make test installs {what}")
        pytest.skip(f"{what} is not installed here (make test installs it)")


class _Handler(http.server.SimpleHTTPRequestHandler):
    """web/ at the root, the test's files under /data/."""

    data = None

    def translate_path(self, path):
        if path.startswith("/data/"):
            return os.path.join(self.data, os.path.basename(path.split("?")[0]))
        return super().translate_path(path)

    def log_message(self, *args):
        pass


@pytest.mark.whole_pipeline
@pytest.mark.skipif(not os.path.isfile(CMU_01_01), reason="the CMU 01_01 clip is not in this checkout")
def test_the_viewer_plays_the_runtime_as_blender_evaluates(scene, tmp_path):  # noqa: F811
    _needs(CHROMIUM, "Debian's chromium")
    _needs(os.path.join(WEB, "node_modules", "playwright-core"), "the web viewer's npm packages")
    motion = ("--bvh", CMU_01_01, "--bvh-scale", "0.056", "--frames", "1:60")
    cli("export-gltf", scene, *motion, "--out", tmp_path / "kimono.glb")
    cli("evaluate", scene, *motion, "--out", tmp_path / "evaluate.jsonl")
    handler = functools.partial(_Handler, directory=WEB)
    _Handler.data = str(tmp_path)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/index.html?file=/data/kimono.glb&paused=1"
        done = subprocess.run(["node", os.path.join(REPO, "tests", "web", "browser_check.mjs"), url,
                               str(tmp_path / "evaluate.jsonl"), str(tmp_path / "shot.png")],
                              capture_output=True, text=True, timeout=600, env=dict(os.environ, CHROMIUM=CHROMIUM))
    finally:
        server.shutdown()
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["errors"] == [] and summary["frames"] == 60 == summary["glb_frames"]
    assert summary["live_vs_evaluate"] <= 1e-5, summary
    assert summary["baked_vs_keys"] <= 1e-6, summary
    assert (tmp_path / "shot.png").stat().st_size > 10_000
    if os.environ.get("KIMONO_WEB_SHOT"):  # keep the screenshot (the lab's web measurement)
        shutil.copy(tmp_path / "shot.png", os.environ["KIMONO_WEB_SHOT"])
    print(f"\n  web viewer: {json.dumps(summary)}")
