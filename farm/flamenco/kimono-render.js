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
    { key: "bvh_scale", type: "float", default: 0.056, description: "Scale of a BVH clip" },
    { key: "bone_map", type: "string", subtype: "file_path", default: "",
      description: "A bone map file (JSON) instead of the presets' detection" },
    { key: "frames", type: "string", required: true, default: "1-48",
      description: "Frame range, A-B" },
    { key: "chunk_size", type: "int32", default: 8, description: "Frames one render task renders" },
    { key: "engine", type: "string", choices: ["CYCLES", "EEVEE", "WORKBENCH"], default: "CYCLES" },
    { key: "resolution", type: "string", default: "1280x720", description: "WIDTHxHEIGHT" },
    { key: "samples", type: "int32", default: 16 },
    { key: "output_dir", type: "string", subtype: "dir_path", required: true,
      description: "Where prepared.blend, frames/, render.mp4 and contact_sheet.png go" },
  ],
};

function frameRange(frames) {
  const match = /^\s*(-?\d+)\s*-\s*(-?\d+)\s*$/.exec(frames);
  if (!match) throw `frames must look like 1-48, got "${frames}"`;
  const start = parseInt(match[1], 10), end = parseInt(match[2], 10);
  if (end < start) throw `frames ${frames}: the end comes before the start`;
  return [start, end];
}

function kimono(args) {
  // The add-on's command line, as Blender runs it where the extension is installed.
  return author.Command("exec", { exe: "{blender}", args: ["--background", "-c", "kimono"].concat(args) });
}

function compileJob(job) {
  const settings = job.settings;
  const [start, end] = frameRange(settings.frames);
  const chunk = Math.max(1, settings.chunk_size | 0);
  const prepared = path.join(settings.output_dir, "prepared.blend");
  const framesDir = path.join(settings.output_dir, "frames");

  const motion = [];
  if (settings.motion_kind === "bvh") motion.push("--bvh", settings.motion_file, "--bvh-scale", String(settings.bvh_scale));
  else if (settings.motion_kind === "fbx") motion.push("--fbx", settings.motion_file);
  else if (settings.motion_kind === "kinect") motion.push("--kinect", settings.motion_file);
  else if (settings.motion_kind !== "none") throw `motion_kind must be none, bvh, fbx or kinect, got "${settings.motion_kind}"`;
  if (settings.motion_kind !== "none" && !settings.motion_file) throw "motion_file is needed with a motion_kind";
  if (settings.bone_map) motion.push("--bone-map", settings.bone_map);

  const prepare = author.Task("prepare", "blender");
  prepare.addCommand(kimono(["farm-prepare", settings.scene].concat(motion, [
    "--frames", `${start}:${end}`, "--engine", settings.engine, "--resolution", settings.resolution,
    "--samples", String(settings.samples), "--out", prepared, "--overwrite"])));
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
  assemble.addCommand(kimono(["assemble", framesDir, "--mp4", path.join(settings.output_dir, "render.mp4"),
                              "--sheet", path.join(settings.output_dir, "contact_sheet.png"), "--overwrite"]));
  for (const task of renders) assemble.addDependency(task);
  job.addTask(assemble);
}
