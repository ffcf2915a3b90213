"""The web viewer in a real browser: headless Chromium loads the page from the viewer's own
server (web/serve.mjs) with a glTF the add-on exported (the example garment on CMU 01_01),
steps through every frame, and the runtime's live weights equal Blender's ``evaluate`` on each
(the baked ones its key values); the camera stands in front of the character, playback keeps
the clip's rate, a file of another origin is refused, and the page logs no error."""
import json
import os
import shutil
import subprocess

import pytest
from test_cli import CMU_01_01, REPO, cli, delivery, scene  # noqa: F401 (fixtures)

from kimono_lab import web_server

WEB = os.path.join(REPO, "web")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def _needs(path, what):
    if not os.path.exists(path):
        if os.environ.get("CI"):
            pytest.fail(f"{path} is missing: make test installs {what}")
        pytest.skip(f"{what} is not installed here (make test installs it)")


@pytest.mark.whole_pipeline
@pytest.mark.skipif(not os.path.isfile(CMU_01_01), reason="the CMU 01_01 clip is not in this checkout")
def test_the_viewer_plays_the_runtime_as_blender_evaluates(scene, tmp_path):  # noqa: F811
    _needs(CHROMIUM, "Debian's chromium")
    _needs(os.path.join(WEB, "node_modules", "playwright-core"), "the web viewer's npm packages")
    motion = ("--bvh", CMU_01_01, "--bvh-scale", "0.056", "--frames", "1:60")
    data = tmp_path / "data"
    data.mkdir()
    cli("export-gltf", scene, *motion, "--out", data / "kimono.glb")
    cli("evaluate", scene, *motion, "--out", tmp_path / "evaluate.jsonl")
    with web_server.serve({"data": data}) as base:
        done = subprocess.run(["node", os.path.join(REPO, "tests", "web", "browser_check.mjs"),
                               f"{base}index.html?file=/data/kimono.glb&paused=1", str(tmp_path / "evaluate.jsonl"),
                               str(tmp_path / "shot.png")],
                              capture_output=True, text=True, timeout=600, env=dict(os.environ, CHROMIUM=CHROMIUM))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["errors"] == [], summary["errors"]
    assert summary["frames"] == 60 == summary["glb_frames"]
    assert summary["live_vs_evaluate"] <= 1e-5, summary
    assert summary["baked_vs_keys"] <= 1e-6, summary
    # The camera on the side the character faces at the first frame (its toes or arms, taken apart
    # from the viewer's own reckoning), and the screenshot's frame seen from the front too.
    assert summary["front_first_frame"] > 0.5, summary
    assert summary["front_shot_frame"] > 0, summary
    # Playback by the clock: drawing slower than the clip (software GL) skips frames, so more
    # clip frames play than are drawn.
    if summary["page_fps"] < summary["clip_fps"] / 2:
        assert summary["played_fps"] > 2 * summary["page_fps"], summary
    assert "loads files from" in (summary["other_origin_refusal"] or ""), summary
    assert summary["other_origin_requests"] == [], summary
    assert (tmp_path / "shot.png").stat().st_size > 10_000
    if os.environ.get("KIMONO_WEB_SHOT"):  # keep the screenshot (the lab's web measurement)
        shutil.copy(tmp_path / "shot.png", os.environ["KIMONO_WEB_SHOT"])
    print(f"\n  web viewer: {json.dumps(summary)}")
