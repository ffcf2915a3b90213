// Loads the web viewer in headless Chromium (Debian's, driven by playwright-core), steps
// through every frame and compares the runtime's live weights with Blender's `evaluate`
// output; checks where the camera stands against the way the character faces (from its toes or
// its left and right arms, apart from the viewer's own reckoning), that a ?file= of another origin is refused, and that
// the page logs no error; prints a JSON summary and takes a screenshot at a frame that shows
// the character's front (frame SHOT_FRAME, counted from 1 as the viewer shows it, if given).
// Run by tests/blender/test_web.py and kimono_lab/web_check.py:
//   node tests/web/browser_check.mjs URL EVALUATE.jsonl SHOT.png [SHOT_FRAME]
import fs from "node:fs";
import { chromium } from "../../web/node_modules/playwright-core/index.mjs";

const [url, evaluated, shot, asked] = process.argv.slice(2);
const lines = fs.readFileSync(evaluated, "utf8").trim().split("\n").map((line) => JSON.parse(line));
const names = lines[0].database.targets.map((t) => t.name);
const frames = lines.slice(1);

// The way the character faces, horizontally: each toe joint less the joint it hangs from; for a
// rig without toes, its Left... joints less its Right... ones turned a quarter about up (a
// character whose left is +X faces +Z). Worked out here apart from the viewer's web/facing.js.
function characterForward(joints) {
  const byName = new Map(joints.map((j) => [j.name, j]));
  const toes = [0, 0, 0];
  const left = [0, 0, 0];
  for (const joint of joints) {
    const parent = byName.get(joint.parent);
    if (/toe/i.test(joint.name) && parent && !/toe/i.test(parent.name)) {
      for (let i = 0; i < 3; i++) toes[i] += joint.position[i] - parent.position[i];
    }
    const right = joint.name.startsWith("Left") && byName.get(`Right${joint.name.slice(4)}`);
    if (right) for (let i = 0; i < 3; i++) left[i] += joint.position[i] - right.position[i];
  }
  for (const [x, z] of [[toes[0], toes[2]], [-left[2], left[0]]]) {
    const n = Math.hypot(x, z);
    if (n > 1e-9) return [x / n, 0, z / n];
  }
  return null;
}

// The cosine between the character's forward and the way from it to the camera, horizontally.
function frontness(forward, view) {
  const d = [view.camera[0] - view.target[0], 0, view.camera[2] - view.target[2]];
  return (forward[0] * d[0] + forward[2] * d[2]) / Math.hypot(d[0], d[2]);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--no-sandbox"],
});
try {
  // A request the browser itself aborts (net::ERR_ABORTED, seen for the 17 MB file on some runs)
  // is no error when the page loads all the same: that the viewer loaded is checked below.
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  const errors = [];
  page.on("pageerror", (error) => errors.push(`page: ${error}`));
  page.on("console", (message) => { if (message.type() === "error") errors.push(`console: ${message.text()}`); });
  page.on("response", (response) => { if (response.status() >= 400) errors.push(`${response.status()}: ${response.url()}`); });
  page.on("requestfailed", (request) => {
    const reason = request.failure()?.errorText;
    if (reason === "net::ERR_ABORTED") console.error(`browser check: aborted by the browser: ${request.url()}`);
    else errors.push(`failed: ${request.url()}: ${reason}`);
  });
  await page.goto(url);
  await page.waitForFunction(() => window.kimono !== undefined || document.getElementById("error").textContent, null,
                             { timeout: 120000 });
  const failure = await page.evaluate(() => (window.kimono ? "" : document.getElementById("error").textContent));
  if (failure) errors.push(`the viewer did not load: ${failure}`);
  if (errors.length) throw new Error(errors.join("; "));
  const count = await page.evaluate(() => window.kimono.frames);
  const targets = await page.evaluate(() => window.kimono.targets);
  const view = await page.evaluate(() => window.kimono.view());
  let worst = 0;
  let bakedWorst = 0;
  const facing = [];
  for (let i = 0; i < Math.min(count, frames.length); i++) {
    const shown = await page.evaluate((index) => window.kimono.showFrame(index, false), i);
    targets.forEach((target, k) => {
      const expected = frames[i].targets[target.name].ratio;
      worst = Math.max(worst, Math.abs(shown.ratios[k] - expected));
      bakedWorst = Math.max(bakedWorst, Math.abs(shown.baked[target.morph] - frames[i].keys[target.name]));
    });
    const forward = characterForward(await page.evaluate(() => window.kimono.joints()));
    facing.push(forward ? frontness(forward, view) : null);
  }
  const costs = [];
  for (let i = 0; i < 9; i++) costs.push(await page.evaluate(() => window.kimono.timeRuntime(2000)));
  costs.sort((a, b) => a - b);
  // The screenshot: the frame asked for, else the frame nearest the middle of those the camera
  // sees from the front.
  const middle = Math.floor(facing.length / 2);
  const front = facing.map((f, i) => [f ?? -2, i]).filter(([f]) => f >= 0.9);
  const shotFrame = asked ? Math.min(Math.max(Number(asked) - 1, 0), facing.length - 1) : front.length
    ? front.sort((a, b) => Math.abs(a[1] - middle) - Math.abs(b[1] - middle))[0][1]
    : facing.reduce((best, f, i) => ((f ?? -2) > (facing[best] ?? -2) ? i : best), 0);
  await page.evaluate(() => { window.kimono.setMode("live"); });
  await page.evaluate((index) => window.kimono.showFrame(index), shotFrame);
  await page.screenshot({ path: shot });
  // The page playing for five seconds: frames drawn a second (software GL), and clip frames
  // played a second (by the clock).
  const rate = await page.evaluate(() => window.kimono.measureFrameRate(5));
  const clipFps = await page.evaluate(() => window.kimono.fps);

  // Another origin in ?file= (the same server under another name is another origin): refused
  // before any request leaves for it.
  const other = new URL(url);
  const elsewhere = `http://localhost:${other.port}/kimono.glb`;
  other.searchParams.set("file", elsewhere);
  const second = await browser.newPage();
  const requested = [];
  second.on("request", (request) => { if (new URL(request.url()).origin !== new URL(url).origin) requested.push(request.url()); });
  await second.goto(other.href);
  await second.waitForFunction(() => window.kimono !== undefined || document.getElementById("error").textContent, null,
                               { timeout: 60000 });
  const refusal = await second.evaluate(() => (window.kimono ? null : document.getElementById("error").textContent));

  console.log(JSON.stringify({
    frames: Math.min(count, frames.length), glb_frames: count, targets: names.length,
    live_vs_evaluate: worst, baked_vs_keys: bakedWorst,
    runtime_ms_median: costs[Math.floor(costs.length / 2)], page_fps: rate.drawn, played_fps: rate.played, clip_fps: clipFps,
    facing_from: view.from, front_first_frame: facing[0], shot_frame: shotFrame, front_shot_frame: facing[shotFrame],
    other_origin_refusal: refusal, other_origin_requests: requested, errors,
  }));
} finally {
  await browser.close();
}
