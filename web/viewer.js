// The web viewer: a glTF written by the add-on's Export glTF, played with its motion by the
// clock at the clip's frame rate (frames skipped when drawing is slower), with a scrubber; the
// garment's morph weights either as Blender sampled them (baked) or set each frame by the
// reference runtime from the skeleton (live), with a plot of the ratios over the clip. The
// camera starts in front of the character, from the way its skeleton faces at the first frame.
// ?file=NAME.glb picks the file (default kimono.glb; from this page's origin only, or those its
// kimono-allowed-origins meta tag names); ?paused starts paused. window.kimono is the page's
// handle for tests.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { KimonoDriver } from "./kimono-runtime.js";
import { characterFacing } from "./facing.js";

const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);
const ui = { ui: $("ui"), play: $("play"), scrub: $("scrub"), info: $("info"), error: $("error"), loading: $("loading"),
             loaded: $("loaded"), progress: $("progress"), chart: $("chart"), plot: $("plot"), legend: $("legend") };

// ?file= resolved against the page, and loaded only from the page's own origin (or one the page
// itself allows): a link someone sends cannot make the viewer fetch from another site.
function fileToLoad(value) {
  const own = document.querySelector('meta[name="kimono-allowed-origins"]')?.content ?? "";
  const allowed = new Set([location.origin]);
  for (const origin of own.split(/\s+/).filter(Boolean)) {
    try { allowed.add(new URL(origin).origin); } catch { /* not an origin: allows nothing */ }
  }
  let url = null;
  try { url = new URL(value, location.href); } catch { /* refused below */ }
  if (!url || !["http:", "https:"].includes(url.protocol) || !allowed.has(url.origin)) {
    throw new Error(`?file=${value.slice(0, 120)}: the viewer loads files from ${[...allowed].join(", ")} only`);
  }
  return url;
}

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(innerWidth, innerHeight);
document.body.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x16171b);
scene.add(new THREE.HemisphereLight(0xffffff, 0x333344, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
scene.add(sun, sun.target);
const camera = new THREE.PerspectiveCamera(30, innerWidth / innerHeight, 0.05, 50);
const controls = new OrbitControls(camera, renderer.domElement);

// The sample's materials shade by a vertex attribute in Blender, which glTF does not carry:
// plain colours by material name instead, both sides drawn (a sleeve's inside shows).
const COLOURS = { Kimono: 0x21386f, Obi: 0xc79430, Eri: 0xebe6d6, Skin: 0xcc9e85 };
const colourOf = (k) => `hsl(${(k * 137.508) % 360}, 72%, 62%)`;  // the golden angle: neighbours differ
const megabytes = (bytes) => (bytes / 1e6).toFixed(1);

function frameTimes(gltf) {
  // The morph weight track's key times: one per frame Blender sampled.
  for (const clip of gltf.animations) {
    const track = clip.tracks.find((t) => t.name.endsWith(".morphTargetInfluences"));
    if (track) return Array.from(track.times);
  }
  return [0];
}

// At most ``most`` frame indices spread evenly over ``count``: what the plot draws (it is a few
// hundred pixels wide), bounding the work at load for a clip of any length.
function sampled(count, most = 1500) {
  const step = Math.max(1, Math.ceil(count / most));
  const out = [];
  for (let i = 0; i < count; i += step) out.push(i);
  if (out[out.length - 1] !== count - 1) out.push(count - 1);
  return out;
}

// A tick spacing of 1, 2 or 5 times a power of ten giving at most ``most`` ticks over ``span``.
function tickStep(span, most) {
  const rough = span / most;
  const power = 10 ** Math.floor(Math.log10(rough));
  return [1, 2, 5, 10].map((m) => m * power).find((s) => s >= rough) ?? 10 * power;
}

async function load(url) {
  const name = decodeURIComponent(url.pathname.split("/").pop() || url.pathname);
  const gltf = await new GLTFLoader().loadAsync(url.href, (event) => {
    if (event.lengthComputable && event.total > 0) {
      ui.progress.max = 1;
      ui.progress.value = event.loaded / event.total;
      ui.loaded.textContent = `loading ${name}: ${megabytes(event.loaded)} of ${megabytes(event.total)} MB`;
    } else {
      ui.progress.removeAttribute("value");  // indeterminate: the size is not known
      ui.loaded.textContent = `loading ${name}: ${megabytes(event.loaded)} MB`;
    }
  });
  ui.loaded.textContent = `reading ${name}…`;
  return gltf;
}

async function start() {
  const gltf = await load(fileToLoad(params.get("file") ?? "kimono.glb"));
  gltf.scene.traverse((object) => {
    // A skinned body moves far from where its bounds were first taken: never culled for that.
    if (object.isSkinnedMesh) object.frustumCulled = false;
    for (const material of [object.material].flat().filter(Boolean)) {
      material.side = THREE.DoubleSide;
      const name = Object.keys(COLOURS).find((key) => material.name.startsWith(key));
      if (name) material.color.setHex(COLOURS[name]);
    }
  });
  scene.add(gltf.scene);
  // Built before the mixer moves anything: the bones' rotations now are the rest.
  const driver = new KimonoDriver(gltf.scene);
  const mesh = driver.meshes[0];
  const targets = driver.database.targets;
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const times = frameTimes(gltf);
  const count = times.length;
  const step = count > 1 ? (times[count - 1] - times[0]) / (count - 1) : 1 / 24;
  // A looping clip wraps at its duration, the last frame's time: one frame longer, the last
  // frame shows as itself (the page sets the time of each frame itself).
  for (const clip of gltf.animations) {
    clip.duration = times[count - 1] + step;
    mixer.clipAction(clip).play();
  }

  const bones = [];
  gltf.scene.traverse((object) => { if (object.isBone) bones.push(object); });
  const boneName = (bone) => bone.userData.name ?? bone.name;  // the name as exported (three.js drops "." and ":")
  const root = bones.find((bone) => !bone.parent?.isBone);
  const joints = () => {
    gltf.scene.updateMatrixWorld(true);
    return bones.map((bone) => ({ name: boneName(bone), position: bone.getWorldPosition(new THREE.Vector3()).toArray(),
                                  parent: bone.parent?.isBone ? boneName(bone.parent) : null }));
  };

  // The whole clip, once: the ratios live and baked for the plot, and where the root goes.
  ui.loaded.textContent = "evaluating the clip…";
  const samples = sampled(count);
  const series = { live: [], baked: [] };
  const path = [];
  for (const i of samples) {
    mixer.setTime(times[i]);
    series.baked.push(targets.map((t) => mesh.morphTargetInfluences[t.morph]));
    series.live.push(Array.from(driver.update().ratios));
    if (root) path.push(root.getWorldPosition(new THREE.Vector3()));
  }

  // The camera in front of the character as it stands at the first frame, framing all the
  // ground it covers: its box then, moved along with its root over the clip.
  mixer.setTime(times[0]);
  driver.update();
  const facing = characterFacing(joints());
  const first = new THREE.Box3().setFromObject(gltf.scene, true);
  const box = first.clone();
  for (const p of path) box.union(first.clone().translate(p.clone().sub(path[0])));
  const centre = box.getCenter(new THREE.Vector3());
  const radius = box.getSize(new THREE.Vector3()).length() / 2;
  const forward = new THREE.Vector3(...facing.forward);
  const left = new THREE.Vector3(forward.z, 0, -forward.x);  // up x forward: the character's left
  const towards = forward.clone().multiplyScalar(1.5).addScaledVector(left, 0.35).add(new THREE.Vector3(0, 0.08, 0)).normalize();
  camera.near = radius / 100;
  camera.far = radius * 40;
  controls.target.copy(centre);
  sun.position.copy(centre).addScaledVector(forward, 2 * radius).addScaledVector(left, radius);
  sun.position.y += 3 * radius;
  sun.target.position.copy(centre);
  // The view centred in the part of the window the panels leave free (left of the plot, or
  // above it in a narrow window), the character's box fitting it: `place` also moves the
  // camera, a resize only re-centres.
  function freePart() {
    const top = ui.ui.getBoundingClientRect().bottom + 6;
    const chart = ui.chart.hidden ? null : ui.chart.getBoundingClientRect();
    const parts = [{ left: 0, right: chart ? chart.left - 6 : innerWidth, top, bottom: innerHeight },
                   { left: 0, right: innerWidth, top, bottom: chart ? chart.top - 6 : innerHeight }];
    // The larger square a part holds: a character stands about as wide (sleeves out) as tall.
    const side = (p) => Math.min(p.right - p.left, p.bottom - p.top);
    const best = side(parts[0]) >= side(parts[1]) ? parts[0] : parts[1];
    return side(best) >= Math.min(innerWidth, innerHeight) / 3 ? best : { left: 0, right: innerWidth, top: 0, bottom: innerHeight };
  }
  function fit(place) {
    const part = freePart();
    const [wide, high] = [part.right - part.left, part.bottom - part.top];
    camera.aspect = innerWidth / innerHeight;
    camera.setViewOffset(innerWidth, innerHeight, innerWidth / 2 - (part.left + wide / 2), innerHeight / 2 - (part.top + high / 2),
                         innerWidth, innerHeight);
    if (place) {
      // Far enough that every corner of the box is inside the free part's frustum: for a
      // corner at (x, y) across the view and z towards the camera, D >= z + |y| / tan(v), z + |x| / tan(h).
      const tanV = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * (high / innerHeight) * 0.92;
      const tanH = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * (wide / innerHeight) * 0.92;
      const right = new THREE.Vector3().crossVectors(new THREE.Vector3(0, 1, 0), towards).normalize();
      const up = new THREE.Vector3().crossVectors(towards, right);
      let distance = 0;
      for (let corner = 0; corner < 8; corner++) {
        const p = new THREE.Vector3(corner & 1 ? box.max.x : box.min.x, corner & 2 ? box.max.y : box.min.y,
                                    corner & 4 ? box.max.z : box.min.z).sub(centre);
        const z = p.dot(towards);
        distance = Math.max(distance, z + Math.abs(p.dot(up)) / tanV, z + Math.abs(p.dot(right)) / tanH);
      }
      camera.position.copy(centre).addScaledVector(towards, distance);
      controls.update();
    }
    camera.updateProjectionMatrix();
  }

  // The plot: every target's ratio over the clip, on axes, drawn once per mode; each frame
  // copies it and marks the frame shown.
  const plot = ui.plot.getContext("2d");
  const margin = { left: 34, right: 10, top: 18, bottom: 28 };
  const width = ui.plot.width - margin.left - margin.right;
  const height = ui.plot.height - margin.top - margin.bottom;
  const duration = Math.max(times[count - 1] - times[0], step);
  const xOf = (t) => margin.left + ((t - times[0]) / duration) * width;
  const yOf = (r) => margin.top + (1 - r) * height;
  const charts = {};
  function chart(kind) {
    if (charts[kind]) return charts[kind];
    const canvas = document.createElement("canvas");
    canvas.width = ui.plot.width;
    canvas.height = ui.plot.height;
    const c = canvas.getContext("2d");
    c.font = "11px system-ui, sans-serif";
    c.fillStyle = "#bbb";
    c.fillText(`ratio of each target, ${kind === "live" ? "live (the runtime)" : "baked (sampled in Blender)"}`, margin.left, 12);
    c.strokeStyle = "#444";
    c.textAlign = "right";
    c.textBaseline = "middle";
    for (const r of [0, 0.25, 0.5, 0.75, 1]) {
      c.beginPath();
      c.moveTo(margin.left, yOf(r));
      c.lineTo(margin.left + width, yOf(r));
      c.stroke();
      if (r % 0.5 === 0) c.fillText(String(r), margin.left - 5, yOf(r));
    }
    c.textAlign = "center";
    c.textBaseline = "top";
    const tick = tickStep(duration, 8);
    for (let n = Math.ceil(times[0] / tick - 1e-9); n * tick <= times[0] + duration + 1e-9; n++) {
      const x = xOf(n * tick);
      c.beginPath();
      c.moveTo(x, margin.top + height);
      c.lineTo(x, margin.top + height + 4);
      c.stroke();
      c.fillText(`${+(n * tick).toFixed(3)}`, x, margin.top + height + 6);
    }
    c.textAlign = "right";
    c.fillText("time (s)", margin.left + width, margin.top + height + 16);
    c.strokeStyle = "#888";
    c.beginPath();
    c.moveTo(margin.left, margin.top);
    c.lineTo(margin.left, margin.top + height);
    c.lineTo(margin.left + width, margin.top + height);
    c.stroke();
    targets.forEach((_, k) => {
      c.strokeStyle = colourOf(k);
      c.beginPath();
      samples.forEach((i, s) => {
        const [x, y] = [xOf(times[i]), yOf(series[kind][s][k])];
        if (s) c.lineTo(x, y); else c.moveTo(x, y);
      });
      c.stroke();
    });
    charts[kind] = canvas;
    return canvas;
  }
  targets.forEach((target, k) => {
    const entry = document.createElement("div");
    const swatch = document.createElement("span");
    swatch.style.background = colourOf(k);
    entry.append(swatch, target.name);  // text, never markup: the names come from the file
    ui.legend.append(entry);
  });

  let mode = "live";
  let playing = !params.has("paused");
  let frame = 0;
  let clipTime = 0;  // seconds into the clip
  let played = 0;  // seconds of the clip played, all loops counted
  let drawn = 0;
  let rate = { since: performance.now(), drawn: 0, fps: 0 };
  const costs = [];

  function draw() {
    renderer.render(scene, camera);
    plot.clearRect(0, 0, ui.plot.width, ui.plot.height);
    plot.drawImage(chart(mode), 0, 0);
    plot.strokeStyle = "#fff";
    plot.beginPath();
    plot.moveTo(xOf(times[frame]), margin.top);
    plot.lineTo(xOf(times[frame]), margin.top + height);
    plot.stroke();
    drawn += 1;
    rate.drawn += 1;
    const now = performance.now();
    if (now - rate.since >= 1000) rate = { since: now, drawn: 0, fps: (rate.drawn * 1000) / (now - rate.since) };
    ui.info.textContent = `frame ${frame + 1} / ${count} · ${(1 / step).toFixed(0)} fps clip`
      + (rate.fps ? ` · drawing ${rate.fps.toFixed(1)} fps` : "");
  }

  function show(index, render = true) {
    frame = index;
    mixer.setTime(times[index]);  // bones and baked weights at that frame
    const baked = mesh.morphTargetInfluences.slice();
    const began = performance.now();
    const result = driver.update();  // live: the runtime's weights from the bones
    costs.push(performance.now() - began);
    if (costs.length > 4096) costs.splice(0, 2048);
    const live = mesh.morphTargetInfluences.slice();
    if (mode === "baked") driver.meshes.forEach((m) => baked.forEach((w, i) => { m.morphTargetInfluences[i] = w; }));
    ui.scrub.value = String(index);
    if (render) draw();
    return { baked, live, ratios: Array.from(result.ratios) };
  }

  function setPlaying(value) {
    playing = value;
    ui.play.textContent = playing ? "pause" : "play";
  }
  ui.play.addEventListener("click", () => setPlaying(!playing));
  addEventListener("keydown", (event) => {
    if (event.code === "Space" && event.target === document.body) { event.preventDefault(); setPlaying(!playing); }
  });
  ui.scrub.max = String(count - 1);
  ui.scrub.addEventListener("input", () => {
    const index = Number(ui.scrub.value);
    clipTime = index * step;
    show(index);
  });
  document.querySelectorAll("input[name=weights]").forEach((radio) => radio.addEventListener("change", () => {
    mode = radio.value;
    show(frame);
  }));
  controls.addEventListener("change", () => draw());
  addEventListener("resize", () => {
    renderer.setSize(innerWidth, innerHeight);
    fit(false);
    draw();
  });

  ui.loading.hidden = true;
  ui.chart.hidden = false;
  fit(true);
  show(0);
  ui.play.disabled = ui.scrub.disabled = false;
  setPlaying(playing);
  // Playback by the clock: each drawn frame shows the clip's frame at the time elapsed, so a
  // slow draw skips frames instead of slowing the clip down.
  let before = null;
  renderer.setAnimationLoop((now) => {
    if (playing && before !== null) {
      played += (now - before) / 1000;
      clipTime = (clipTime + (now - before) / 1000) % (count * step);
      const index = Math.min(Math.floor(clipTime / step + 1e-9), count - 1);
      if (index !== frame) show(index);
    }
    before = now;
  });

  window.kimono = {
    frames: count,
    fps: 1 / step,
    targets: targets.map((t) => ({ name: t.name, morph: t.morph })),
    setMode: (value) => { mode = value; show(frame); },
    pause: () => setPlaying(false),
    // The weights at a frame; drawn too unless ``draw`` is false (a test stepping every frame).
    showFrame: (index, draw = true) => { setPlaying(false); clipTime = index * step; return show(index, draw); },
    // Where the camera is and looks, and the facing it was placed from.
    view: () => ({ camera: camera.position.toArray(), target: controls.target.toArray(), forward: facing.forward, from: facing.from,
                   box: [box.min.toArray(), box.max.toArray()], first: [first.min.toArray(), first.max.toArray()] }),
    // The skeleton's joints in world space at the frame shown: [{name, position, parent}].
    joints,
    runtimeCosts: () => costs.slice(),
    // The runtime's cost per frame, ms: ``count`` updates timed together (the browser's clock
    // is coarsened to 0.1 ms, more than one update takes).
    timeRuntime: (updates = 2000) => {
      const began = performance.now();
      for (let i = 0; i < updates; i++) driver.update();
      return (performance.now() - began) / updates;
    },
    framesPerSecond: () => rate.fps,
    // Playing for ``seconds``: frames drawn a second, and clip frames played a second (by the
    // clock, the clip's rate however slow the drawing).
    measureFrameRate: (seconds = 5) => new Promise((resolve) => {
      setPlaying(true);
      let first = null;
      const tick = (now) => {
        // Counted from the first tick on: a draw in progress when asked would count otherwise.
        first ??= { now, drawn, played };
        const elapsed = (now - first.now) / 1000;
        if (elapsed < seconds) { requestAnimationFrame(tick); return; }
        setPlaying(false);
        resolve({ drawn: (drawn - first.drawn) / elapsed, played: (played - first.played) / step / elapsed, elapsed });
      };
      requestAnimationFrame(tick);
    }),
  };
}

window.kimonoReady = start().catch((error) => {
  ui.loading.hidden = true;
  ui.error.textContent = String(error.message ?? error);
  throw error;
});
