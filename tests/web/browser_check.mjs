// Loads the web viewer in headless Chromium (Debian's, driven by playwright-core), steps
// through every frame and compares the runtime's live weights with Blender's `evaluate`
// output; prints a JSON summary and takes a screenshot. Run by tests/blender/test_web.py:
//   node tests/web/browser_check.mjs URL EVALUATE.jsonl SHOT.png
import fs from "node:fs";
import { chromium } from "../../web/node_modules/playwright-core/index.mjs";

const [url, evaluated, shot] = process.argv.slice(2);
const lines = fs.readFileSync(evaluated, "utf8").trim().split("\n").map((line) => JSON.parse(line));
const names = lines[0].database.targets.map((t) => t.name);
const frames = lines.slice(1);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--no-sandbox"],
});
try {
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  const errors = [];
  page.on("pageerror", (error) => errors.push(String(error)));
  await page.goto(url);
  await page.waitForFunction(() => window.kimono !== undefined || document.getElementById("error").textContent, null,
                             { timeout: 60000 });
  if (errors.length) throw new Error(errors.join("; "));
  const count = await page.evaluate(() => window.kimono.frames);
  const targets = await page.evaluate(() => window.kimono.targets);
  let worst = 0;
  let bakedWorst = 0;
  for (let i = 0; i < Math.min(count, frames.length); i++) {
    const shown = await page.evaluate((index) => window.kimono.showFrame(index, false), i);
    targets.forEach((target, k) => {
      const expected = frames[i].targets[target.name].ratio;
      worst = Math.max(worst, Math.abs(shown.ratios[k] - expected));
      bakedWorst = Math.max(bakedWorst, Math.abs(shown.baked[target.morph] - frames[i].keys[target.name]));
    });
  }
  const costs = [];
  for (let i = 0; i < 9; i++) costs.push(await page.evaluate(() => window.kimono.timeRuntime(2000)));
  costs.sort((a, b) => a - b);
  await page.evaluate(() => { window.kimono.setMode("live"); });
  await page.evaluate(() => window.kimono.showFrame(Math.floor(window.kimono.frames / 2)));
  await page.screenshot({ path: shot });
  // The page playing for five seconds: its frame rate with software GL.
  const fps = await page.evaluate(() => window.kimono.measureFrameRate(5));
  console.log(JSON.stringify({ frames: Math.min(count, frames.length), glb_frames: count, targets: names.length,
                               live_vs_evaluate: worst, baked_vs_keys: bakedWorst,
                               runtime_ms_median: costs[Math.floor(costs.length / 2)], page_fps: fps, errors }));
} finally {
  await browser.close();
}
