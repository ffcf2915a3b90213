// The web viewer: a glTF written by the add-on's Export glTF, played with its motion; the
// garment's morph weights either as Blender sampled them (baked) or set each frame by the
// reference runtime from the skeleton (live), with a plot of the ratios. ?file=NAME.glb picks
// the file (default kimono.glb). window.kimono is the page's handle for tests.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { KimonoDriver } from "./kimono-runtime.js";

const params = new URLSearchParams(location.search);
const file = params.get("file") ?? "kimono.glb";
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(innerWidth, innerHeight);
document.body.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x16171b);
scene.add(new THREE.HemisphereLight(0xffffff, 0x333344, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(-1.5, 3, -2.5);  // in front of the character (it faces -Z)
scene.add(sun);
const camera = new THREE.PerspectiveCamera(30, innerWidth / innerHeight, 0.05, 50);

const plot = document.getElementById("plot");
const info = document.getElementById("info");
const colours = ["#e6a23c", "#5ab0f0", "#8fd175", "#f07a8a", "#c39bf0", "#f0e05a"];
let mode = "live";
let playing = !params.has("paused");
document.querySelectorAll("input[name=weights]").forEach((radio) => radio.addEventListener("change", () => { mode = radio.value; }));
document.getElementById("play").addEventListener("click", (event) => {
  playing = !playing;
  event.target.textContent = playing ? "pause" : "play";
});

function frameTimes(gltf) {
  // The morph weight track's key times: one per frame Blender sampled.
  for (const clip of gltf.animations) {
    const track = clip.tracks.find((t) => t.name.endsWith(".morphTargetInfluences"));
    if (track) return Array.from(track.times);
  }
  return [0];
}

function frameCamera(object) {
  const box = new THREE.Box3().setFromObject(object);
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  // The character faces glTF's -Z (Blender's -Y); the camera in front, a little to its right.
  camera.position.set(centre.x - size * 0.35, centre.y + size * 0.08, centre.z - size * 1.55);
  camera.lookAt(centre);
}

const history = [];
function drawPlot(driver) {
  const context = plot.getContext("2d");
  context.clearRect(0, 0, plot.width, plot.height);
  context.fillStyle = "#aaa";
  context.fillText(`ratios (${mode})`, 6, 12);
  const joints = driver.database.joints.map((j) => j.name);
  driver.database.targets.forEach((target, k) => {
    context.strokeStyle = colours[(joints.indexOf(target.joint) * 2 + k) % colours.length];
    context.beginPath();
    history.forEach((ratios, i) => {
      const x = (i / Math.max(history.length - 1, 1)) * (plot.width - 12) + 6;
      const y = plot.height - 8 - ratios[k] * (plot.height - 24);
      if (i) context.lineTo(x, y); else context.moveTo(x, y);
    });
    context.stroke();
  });
}

// The sample's materials shade by a vertex attribute in Blender, which glTF does not carry:
// plain colours by material name instead, both sides drawn (a sleeve's inside shows).
const COLOURS = { Kimono: 0x21386f, Obi: 0xc79430, Eri: 0xebe6d6, Skin: 0xcc9e85 };

async function start() {
  const gltf = await new GLTFLoader().loadAsync(file);
  gltf.scene.traverse((object) => {
    for (const material of [object.material].flat().filter(Boolean)) {
      material.side = THREE.DoubleSide;
      const name = Object.keys(COLOURS).find((key) => material.name.startsWith(key));
      if (name) material.color.setHex(COLOURS[name]);
    }
  });
  scene.add(gltf.scene);
  // Built before the mixer moves anything: the bones' rotations now are the rest.
  const driver = new KimonoDriver(gltf.scene);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const times = frameTimes(gltf);
  // A looping clip wraps at its duration, the last frame's time: one frame longer, the last
  // frame shows as itself (the page steps the frames itself).
  const step = times.length > 1 ? times[1] - times[0] : 1 / 24;
  for (const clip of gltf.animations) {
    clip.duration = times[times.length - 1] + step;
    mixer.clipAction(clip).play();
  }
  frameCamera(gltf.scene);
  const costs = [];

  function show(index, render = true) {
    mixer.setTime(times[index]);  // bones and baked weights at that frame
    const baked = driver.meshes[0].morphTargetInfluences.slice();
    const began = performance.now();
    const result = driver.update();  // live: the runtime's weights from the bones
    costs.push(performance.now() - began);
    const live = driver.meshes[0].morphTargetInfluences.slice();
    if (mode === "baked") driver.meshes.forEach((mesh) => baked.forEach((w, i) => { mesh.morphTargetInfluences[i] = w; }));
    history.push(Array.from(mode === "baked" ? driver.database.targets.map((t) => baked[t.morph]) : result.ratios));
    if (history.length > 240) history.shift();
    if (render) {
      renderer.render(scene, camera);
      drawPlot(driver);
    }
    info.textContent = `frame ${index + 1} / ${times.length}`;
    return { baked, live, ratios: Array.from(result.ratios) };
  }

  let frame = 0;
  show(0);
  let last = performance.now();
  let drawn = 0;
  let since = performance.now();
  let fps = 0;
  renderer.setAnimationLoop(() => {
    const now = performance.now();
    if (!playing) return;  // paused: a frame is drawn when it is asked for
    if (now - last >= 1000 * step) {
      frame = (frame + 1) % times.length;
      last = now;
    }
    show(frame);
    drawn += 1;
    if (now - since > 1000) { fps = (drawn * 1000) / (now - since); drawn = 0; since = now; }
  });

  window.kimono = {
    frames: times.length,
    targets: driver.database.targets.map((t) => ({ name: t.name, morph: t.morph })),
    setMode: (value) => { mode = value; },
    pause: () => { playing = false; },
    // The weights at a frame; drawn too unless ``draw`` is false (a test stepping every frame).
    showFrame: (index, draw = true) => { playing = false; frame = index; return show(index, draw); },
    runtimeCosts: () => costs.slice(),
    // The runtime's cost per frame, ms: ``count`` updates timed together (the browser's clock
    // is coarsened to 0.1 ms, more than one update takes).
    timeRuntime: (count = 2000) => {
      const began = performance.now();
      for (let i = 0; i < count; i++) driver.update();
      return (performance.now() - began) / count;
    },
    framesPerSecond: () => fps,
    // Frames drawn per second while playing, over ``seconds``.
    measureFrameRate: (seconds = 5) => new Promise((resolve) => {
      playing = true;
      const began = performance.now(), counted = { n: 0 };  // one tick per frame the loop draws
      const tick = () => {
        counted.n += 1;
        if (performance.now() - began >= seconds * 1000) resolve((counted.n * 1000) / (performance.now() - began));
        else requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }),
  };
}

window.kimonoReady = start().catch((error) => {
  document.getElementById("error").textContent = String(error);
  throw error;
});
