// The Flamenco job type, compiled against a small stand-in for Flamenco's author API (the
// globals `author` and `path` a job type script sees): the tasks, their order and the commands.
// Flamenco itself cannot run here; run with `node --test tests/farm/`.
import { test } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import vm from "node:vm";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const source = fs.readFileSync(path.join(here, "..", "..", "farm", "flamenco", "kimono-render.js"), "utf8");

function load() {
  const author = {
    Task: (name, type) => ({
      name, type, commands: [], dependencies: [],
      addCommand(command) { this.commands.push(command); },
      addDependency(task) { this.dependencies.push(task); },
    }),
    Command: (name, parameters) => ({ name, parameters }),
  };
  const context = { author, path: path.posix };
  vm.createContext(context);
  vm.runInContext(source + "\nthis.JOB_TYPE = JOB_TYPE; this.compileJob = compileJob;", context);
  return context;
}

function defaults(jobType) {
  return Object.fromEntries(jobType.settings.filter((s) => "default" in s).map((s) => [s.key, s.default]));
}

function compile(settings) {
  const { JOB_TYPE, compileJob } = load();
  const tasks = [];
  compileJob({ settings: { ...defaults(JOB_TYPE), scene: "/shots/s01.blend", output_dir: "/renders/s01", ...settings },
               addTask: (task) => tasks.push(task) });
  return tasks;
}

test("the settings Flamenco shows have keys, types and defaults", () => {
  const { JOB_TYPE } = load();
  assert.equal(JOB_TYPE.label, "Kimono Render");
  const keys = JOB_TYPE.settings.map((s) => s.key);
  for (const key of ["scene", "motion_kind", "motion_file", "frames", "chunk_size", "engine", "output_dir"]) {
    assert.ok(keys.includes(key), key);
  }
  for (const setting of JOB_TYPE.settings) assert.ok(setting.type, setting.key);
});

test("prepare, then one render task per chunk, then assemble", () => {
  const tasks = compile({ frames: "1-20", chunk_size: 8 });
  assert.deepEqual(tasks.map((t) => t.name), ["prepare", "render-1-8", "render-9-16", "render-17-20", "assemble"]);
  const [prepare, ...rest] = tasks;
  const assemble = rest.pop();
  for (const render of rest) assert.deepEqual(render.dependencies, [prepare]);
  assert.deepEqual(assemble.dependencies, rest);
});

test("the chunks cover the range once, in order", () => {
  for (const [frames, chunk] of [["1-1", 8], ["5-12", 3], ["-4-4", 4], ["10-100", 7]]) {
    const renders = compile({ frames, chunk_size: chunk }).filter((t) => t.name.startsWith("render-"));
    const covered = renders.flatMap((t) => {
      const args = t.commands[0].parameters.args;
      const first = Number(args[args.indexOf("--frame-start") + 1]), last = Number(args[args.indexOf("--frame-end") + 1]);
      assert.ok(last - first + 1 <= chunk);
      return Array.from({ length: last - first + 1 }, (_, i) => first + i);
    });
    const [start, end] = frames.match(/^(-?\d+)-(-?\d+)$/).slice(1).map(Number);
    assert.deepEqual(covered, Array.from({ length: end - start + 1 }, (_, i) => start + i), frames);
  }
});

test("the commands: the add-on's farm-prepare and check-farm, plain Blender, assemble", () => {
  const [prepare, render, assemble] = compile({ frames: "1-4", chunk_size: 4, motion_kind: "bvh",
                                                motion_file: "/mocap/walk.bvh", engine: "WORKBENCH" });
  // JSON: arrays made inside the script's context have that context's Array.
  const [prep, check] = prepare.commands.map((c) => JSON.parse(JSON.stringify(c.parameters.args)));
  assert.deepEqual(prep.slice(0, 5), ["--background", "-c", "kimono", "farm-prepare", "/shots/s01.blend"]);
  assert.ok(prep.includes("--bvh") && prep.includes("/mocap/walk.bvh") && prep.includes("WORKBENCH"));
  assert.equal(prep[prep.indexOf("--out") + 1], "/renders/s01/prepared.blend");
  assert.deepEqual(check, ["--background", "-c", "kimono", "check-farm", "/renders/s01/prepared.blend"]);
  assert.equal(render.commands[0].name, "blender-render");
  assert.equal(render.commands[0].parameters.blendfile, "/renders/s01/prepared.blend");
  assert.ok(!render.commands[0].parameters.args.includes("kimono"));  // the render workers need no add-on
  assert.ok(assemble.commands[0].parameters.args.includes("/renders/s01/frames"));
});

test("bad settings are refused with a message", () => {
  assert.throws(() => compile({ frames: "1 to 20" }), /frames must look like/);
  assert.throws(() => compile({ frames: "20-1" }), /end comes before the start/);
  assert.throws(() => compile({ motion_kind: "bvh", motion_file: "" }), /motion_file is needed/);
  assert.throws(() => compile({ motion_kind: "c3d", motion_file: "x" }), /motion_kind must be/);
});
