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
  for (const [frames, chunk] of [["1-1", 8], ["5-12", 3], ["0-4", 4], ["10-100", 7], ["0-99999", 1000]]) {
    const renders = compile({ frames, chunk_size: chunk }).filter((t) => t.name.startsWith("render-"));
    const covered = renders.flatMap((t) => {
      const args = t.commands[0].parameters.args;
      const first = Number(args[args.indexOf("--frame-start") + 1]), last = Number(args[args.indexOf("--frame-end") + 1]);
      assert.ok(last - first + 1 <= chunk);
      return Array.from({ length: last - first + 1 }, (_, i) => first + i);
    });
    const [start, end] = frames.match(/^(\d+)-(\d+)$/).slice(1).map(Number);
    assert.deepEqual(covered, Array.from({ length: end - start + 1 }, (_, i) => start + i), frames);
  }
});

test("the commands: the add-on's farm-prepare and check-farm, plain Blender, assemble", () => {
  const [prepare, render, assemble] = compile({ frames: "1-4", chunk_size: 4, motion_kind: "bvh",
                                                motion_file: "/mocap/walk.bvh", engine: "WORKBENCH" });
  // JSON: arrays made inside the script's context have that context's Array.
  const [prep, check] = prepare.commands.map((c) => JSON.parse(JSON.stringify(c.parameters.args)));
  assert.deepEqual(prep.slice(0, 5), ["--background", "-c", "kimono", "farm-prepare", "/shots/s01.blend"]);
  assert.ok(prep.includes("--bvh=/mocap/walk.bvh") && prep.includes("--engine=WORKBENCH"));
  assert.ok(prep.includes("--out=/renders/s01/prepared.blend"));
  assert.deepEqual(check, ["--background", "-c", "kimono", "check-farm", "/renders/s01/prepared.blend"]);
  assert.equal(render.commands[0].name, "blender-render");
  assert.equal(render.commands[0].parameters.blendfile, "/renders/s01/prepared.blend");
  assert.ok(!render.commands[0].parameters.args.includes("kimono"));  // the render workers need no add-on
  assert.ok(assemble.commands[0].parameters.args.includes("/renders/s01/frames"));
});

test("bad settings are refused with a message", () => {
  assert.throws(() => compile({ frames: "1 to 20" }), /frames must look like/);
  assert.throws(() => compile({ frames: "20-1" }), /end comes before the start/);
  assert.throws(() => compile({ frames: "-4-4" }), /frames must look like 1-48 \(frame numbers 0 to 1048574\)/);
  assert.throws(() => compile({ resolution: "97x72" }), /each side even/);
  assert.throws(() => compile({ resolution: "100000x100000" }), /resolution must be WIDTHxHEIGHT/);
  assert.throws(() => compile({ resolution: "2x2" }), /4 to 16384/);
  assert.throws(() => compile({ samples: 0 }), /samples must be a whole number 1 to 65536/);
  assert.throws(() => compile({ samples: -5 }), /samples must be/);
  assert.throws(() => compile({ chunk_size: 0 }), /chunk_size must be a whole number 1 to 100000/);
  assert.throws(() => compile({ chunk_size: 2.5 }), /chunk_size must be/);
  assert.throws(() => compile({ bvh_scale: Infinity }), /bvh_scale must be a positive number/);
  assert.throws(() => compile({ scene: "" }), /scene must be a path/);
  assert.throws(() => compile({ motion_kind: "bvh", motion_file: "" }), /motion_file is needed/);
  assert.throws(() => compile({ motion_kind: "c3d", motion_file: "x" }), /motion_kind must be/);
});

// The timeout turns a loop that never ends (what this guards against) into a failure, not a hang.
test("a frame range near 2^53 or of millions of frames is refused before any task is made", { timeout: 120000 }, () => {
  // Near 2^53, adding a chunk to a frame number changes nothing: a loop over chunks would never end.
  for (const frames of ["9007199254740990-9007199254740992", "9007199254740991-9007199254740991", "1-1e9"]) {
    assert.throws(() => compile({ frames, chunk_size: 1 }), /frames must look like 1-48/, frames);
  }
  assert.throws(() => compile({ frames: "1-3000000" }), /frame numbers must be 0 to 1048574/);
  assert.throws(() => compile({ frames: "0-1048574", chunk_size: 100000 }), /1048575 frames; at most 100000 in one job/);
  assert.throws(() => compile({ chunk_size: 2 ** 53 }), /chunk_size must be a whole number 1 to 100000/);
  assert.equal(compile({ frames: "0-99999", chunk_size: 1 }).length, 100000 + 2);  // the most a job makes
});

// Quotes, $( ), backticks, newlines, ; and &&, and Flamenco-looking {variables}: none of it may
// become code, so each must reach a command whole, as one argument.
const HOSTILE = "x'$(touch owned)'\"$(touch owned)\"`touch owned`;touch owned && touch owned\n|| rm -rf ~ {blender} -P evil.py";

test("hostile values reach the commands verbatim, each as one argument, never as a shell line", () => {
  const settings = { scene: `/shots/${HOSTILE}.blend`, motion_kind: "bvh", motion_file: `-${HOSTILE}`, bvh_scale: 0.056,
                     bone_map: HOSTILE, output_dir: `/renders/${HOSTILE}`, frames: "1-2", chunk_size: 2 };
  const [prepare, render, assemble] = compile(settings);
  const commands = [prepare, render, assemble].flatMap((t) => t.commands.map((c) => JSON.parse(JSON.stringify(c))));
  for (const command of commands) {
    assert.ok(["exec", "blender-render"].includes(command.name), command.name);  // Flamenco runs these without a shell
    assert.equal(command.parameters.exe, "{blender}");  // the program is the Manager's, never a setting
  }
  const out = `/renders/${HOSTILE}`;
  const kimonoArgs = ["--background", "-c", "kimono"];
  assert.deepEqual(commands[0].parameters.args, [...kimonoArgs, "farm-prepare", settings.scene, `--bvh=-${HOSTILE}`,
    "--bvh-scale=0.056", `--bone-map=${HOSTILE}`, "--frames=1:2", "--engine=CYCLES", "--resolution=1280x720",
    "--samples=16", `--out=${out}/prepared.blend`, "--overwrite"]);
  assert.deepEqual(commands[1].parameters.args, [...kimonoArgs, "check-farm", `${out}/prepared.blend`]);
  assert.equal(commands[2].parameters.blendfile, `${out}/prepared.blend`);
  assert.equal(commands[2].parameters.args[1], `${out}/frames/frame_####`);
  assert.deepEqual(commands[3].parameters.args, [...kimonoArgs, "assemble", `${out}/frames`,
    `--mp4=${out}/render.mp4`, `--sheet=${out}/contact_sheet.png`, "--overwrite"]);
});

test("hostile values in the checked settings are refused, whole", () => {
  const checked = { frames: /frames must look like/, chunk_size: /chunk_size must be/, samples: /samples must be/,
                    resolution: /resolution must be/, engine: /engine must be one of/, bvh_scale: /bvh_scale must be/,
                    motion_kind: /motion_kind must be/ };
  for (const [key, message] of Object.entries(checked)) {
    for (const value of [HOSTILE, `1280x720;touch owned`, `1-2\ntouch owned`, "8 && touch owned"]) {
      assert.throws(() => compile({ [key]: value, motion_file: "/mocap/walk.bvh" }), message, `${key}=${JSON.stringify(value)}`);
    }
  }
  assert.throws(() => compile({ scene: `/shots/a\0b.blend` }), /without NUL/);
});

test("a BVH clip's scale is left to the clip unless given", () => {
  const [prepare] = compile({ motion_kind: "bvh", motion_file: "/clips/walk.bvh" });
  const args = prepare.commands[0].parameters.args;
  assert.ok(args.includes("--bvh=/clips/walk.bvh") && !args.some((a) => a.startsWith("--bvh-scale")), args.join(" "));
  const [given] = compile({ motion_kind: "bvh", motion_file: "/clips/walk.bvh", bvh_scale: 0.01 });
  assert.ok(given.commands[0].parameters.args.includes("--bvh-scale=0.01"));
});
