// SPDX-License-Identifier: GPL-3.0-or-later
//
// Flamenco job type: render a driven kimono scene on a Flamenco farm (Flamenco 3).
//
//   prepare     the motion followed, the ratios baked, the render set, every file packed:
//               a .blend plain Blender renders the same without the add-on (checked with check-farm)
//   render-A-B  one task per chunk of frames, plain Blender on the prepared file
//   assemble    the frames joined into an MP4 and a contact sheet
//
// Install: copy this file into the "scripts" folder beside the Flamenco Manager executable and
// restart the Manager; the job type appears as "Kimono Render". The workers that run "prepare"
// and "assemble" need the kimono extension installed; the render workers need only Blender.
// Every setting reaches the commands as an argument of its own, never through a shell; the
// numbers and the resolution are checked against the add-on's limits when the job is compiled.
// See docs/farm.md.

const JOB_TYPE = {
  label: "Kimono Render",
  description: "Render a kimono scene driven by motion capture; the render workers need no add-on",
  settings: [
    { key: "scene", type: "string", subtype: "file_path", required: true,
      description: "The driven scene (.blend)" },
    { key: "motion_kind", type: "string", choices: ["none", "bvh", "fbx", "kinect"], default: "none",
      description: "The motion the armature follows (none: the scene's own animation)" },
    { key: "motion_file", type: "string", subtype: "file_path", default: "",
      description: "The clip or Kinect table, with motion_kind" },
    { key: "bvh_scale", type: "float", default: 0, description: "A BVH clip's unit in metres; 0: found from its skeleton's height" },
    { key: "bone_map", type: "string", subtype: "file_path", default: "",
      description: "A bone map file (JSON) instead of the presets' detection" },
    { key: "frames", type: "string", required: true, default: "1-48",
      description: "Frame range, A-B: frame numbers 0 to 1048574, at most 100000 frames" },
    { key: "chunk_size", type: "int32", default: 8, description: "Frames one render task renders (1 to 100000)" },
    { key: "engine", type: "string", choices: ["CYCLES", "EEVEE", "WORKBENCH"], default: "CYCLES" },
    { key: "resolution", type: "string", default: "1280x720",
      description: "WIDTHxHEIGHT, each side even (the MP4 needs it) and 4 to 16384" },
    { key: "samples", type: "int32", default: 16, description: "Samples per pixel, 1 to 65536" },
    { key: "output_dir", type: "string", subtype: "dir_path", required: true,
      description: "Where prepared.blend, frames/, render.mp4 and contact_sheet.png go" },
  ],
};

// The limits the add-on's farm-prepare checks (kimono_addon/core/limits.py; docs/farm.md,
// "Limits"), checked here first so that a typo is refused when the job is submitted, and so that
// the loop over chunks below runs at most MAX_FRAMES times, whatever the numbers.
const FRAME_RANGE = [0, 1048574];  // a Blender scene's frame numbers
const MAX_FRAMES = 100000;  // frames in one job: about an hour at 24 fps
const RESOLUTION_RANGE = [4, 16384];  // pixels a side
const SAMPLES_RANGE = [1, 65536];
const BVH_SCALE_MAX = 10000;
const MAX_PATH = 4096;

function frameRange(frames) {
  // At most 7 digits a number: no value near 2^53, where adding a chunk would change nothing.
  const match = typeof frames === "string" && /^\s*(\d{1,7})\s*-\s*(\d{1,7})\s*$/.exec(frames);
  if (!match) throw `frames must look like 1-48 (frame numbers ${FRAME_RANGE[0]} to ${FRAME_RANGE[1]}), got ${JSON.stringify(frames)}`;
  const start = Number(match[1]), end = Number(match[2]);
  if (end < start) throw `frames ${frames}: the end comes before the start`;
  if (end > FRAME_RANGE[1]) throw `frames ${frames}: frame numbers must be ${FRAME_RANGE[0]} to ${FRAME_RANGE[1]}`;
  if (end - start + 1 > MAX_FRAMES) throw `frames ${frames}: ${end - start + 1} frames; at most ${MAX_FRAMES} in one job`;
  return [start, end];
}

function integer(value, name, [least, most]) {
  if (!Number.isSafeInteger(value) || value < least || value > most) {
    throw `${name} must be a whole number ${least} to ${most}, got ${JSON.stringify(value)}`;
  }
  return value;
}

function resolution(text) {
  const match = typeof text === "string" && /^(\d{1,5})x(\d{1,5})$/.exec(text);
  const sides = match ? [Number(match[1]), Number(match[2])] : [];
  const [least, most] = RESOLUTION_RANGE;
  if (!match || sides.some((side) => side < least || side > most || side % 2)) {
    // Even: the assemble task's H.264 MP4 needs it, and would fail only after the whole render.
    throw `resolution must be WIDTHxHEIGHT, each side even and ${least} to ${most}, got ${JSON.stringify(text)}`;
  }
  return text;
}

function pathSetting(value, name, required) {
  // Passed on as one argument each, never through a shell; only what no argument can hold is refused.
  if (typeof value !== "string" || (required && !value)) throw `${name} must be a path, got ${JSON.stringify(value)}`;
  if (value.includes("\0") || value.length > MAX_PATH) throw `${name} must be a path of at most ${MAX_PATH} characters, without NUL`;
  return value;
}

function kimono(args) {
  // The add-on's command line, as Blender runs it where the extension is installed.
  return author.Command("exec", { exe: "{blender}", args: ["--background", "-c", "kimono"].concat(args) });
}

function compileJob(job) {
  // Every setting is checked before a task is made; each value then goes into a command as an
  // argument of its own (Flamenco runs commands without a shell), never pasted into a line.
  const settings = job.settings;
  const [start, end] = frameRange(settings.frames);
  const chunk = integer(settings.chunk_size, "chunk_size", [1, MAX_FRAMES]);
  const samples = integer(settings.samples, "samples", SAMPLES_RANGE);
  const size = resolution(settings.resolution);
  const engines = JOB_TYPE.settings.find((s) => s.key === "engine").choices;
  if (!engines.includes(settings.engine)) throw `engine must be one of ${engines.join(", ")}, got ${JSON.stringify(settings.engine)}`;
  const scale = settings.bvh_scale;
  if (!(typeof scale === "number" && scale >= 0 && scale <= BVH_SCALE_MAX)) {
    throw `bvh_scale must be a positive number up to ${BVH_SCALE_MAX} (or 0: found from the clip), got ${JSON.stringify(scale)}`;
  }
  const scene = pathSetting(settings.scene, "scene", true);
  const outputDir = pathSetting(settings.output_dir, "output_dir", true);
  const motionFile = pathSetting(settings.motion_file || "", "motion_file", false);
  const boneMap = pathSetting(settings.bone_map || "", "bone_map", false);
  const prepared = path.join(outputDir, "prepared.blend");
  const framesDir = path.join(outputDir, "frames");

  // --option=value: a value that begins with "-" stays the option's value.
  const motion = [];
  if (settings.motion_kind === "bvh") motion.push(`--bvh=${motionFile}`, ...(scale ? [`--bvh-scale=${scale}`] : []));
  else if (settings.motion_kind === "fbx") motion.push(`--fbx=${motionFile}`);
  else if (settings.motion_kind === "kinect") motion.push(`--kinect=${motionFile}`);
  else if (settings.motion_kind !== "none") throw `motion_kind must be none, bvh, fbx or kinect, got ${JSON.stringify(settings.motion_kind)}`;
  if (settings.motion_kind !== "none" && !motionFile) throw "motion_file is needed with a motion_kind";
  if (boneMap) motion.push(`--bone-map=${boneMap}`);

  const prepare = author.Task("prepare", "blender");
  prepare.addCommand(kimono(["farm-prepare", scene].concat(motion, [
    `--frames=${start}:${end}`, `--engine=${settings.engine}`, `--resolution=${size}`,
    `--samples=${samples}`, `--out=${prepared}`, "--overwrite"])));
  prepare.addCommand(kimono(["check-farm", prepared]));
  job.addTask(prepare);

  const renders = [];
  for (let first = start; first <= end; first += chunk) {
    const last = Math.min(first + chunk - 1, end);
    const task = author.Task(`render-${first}-${last}`, "blender");
    task.addCommand(author.Command("blender-render", {
      exe: "{blender}",
      exeArgs: "{blenderArgs}",
      argsBefore: [],
      blendfile: prepared,
      args: ["--render-output", path.join(framesDir, "frame_####"), "--render-format", "PNG",
             "--use-extension", "1", "--frame-start", String(first), "--frame-end", String(last), "--render-anim"],
    }));
    task.addDependency(prepare);
    job.addTask(task);
    renders.push(task);
  }

  const assemble = author.Task("assemble", "blender");
  assemble.addCommand(kimono(["assemble", framesDir, `--mp4=${path.join(outputDir, "render.mp4")}`,
                              `--sheet=${path.join(outputDir, "contact_sheet.png")}`, "--overwrite"]));
  for (const task of renders) assemble.addDependency(task);
  job.addTask(assemble);
}
