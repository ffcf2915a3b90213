// The kimono's example database, live in the browser or any JavaScript engine: the reference
// runtime of the glTF extras `kimono_database` (schema "kimono-database", version 1) that the
// Blender add-on's Export glTF writes. Each frame it reads each driving joint's rotation from
// the skeleton and sets the garment's morph target weights, as the add-on sets its shape keys.
//
// The math is plain JavaScript (no dependency) and follows kimono_addon/core (database.py,
// quaternion.py, ratios.py) operation for operation; KimonoDriver is the glue to a three.js
// scene loaded with GLTFLoader (it only reads `quaternion`, `userData` and
// `morphTargetInfluences`, so it imports nothing). Quaternions are [w, x, y, z] as in Blender.

export const SCHEMA = "kimono-database";
export const VERSION = 1;
export const MODES = ["paper", "smooth", "fitted"];
export const FALLBACKS = ["nearest", "rest"];

export function unit(q) {
  const n = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n >= 1e-12 && Number.isFinite(n))) throw new RangeError(`not a rotation: [${q}]`);
  return [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
}

// The relative rotation a^-1 b of two unit quaternions: its w and vector part.
function relative(a, b) {
  const [aw, ax, ay, az] = a;
  const [bw, bx, by, bz] = b;
  return [
    aw * bw + ax * bx + ay * by + az * bz,
    aw * bx - bw * ax - (ay * bz - az * by),
    aw * by - bw * ay - (az * bx - ax * bz),
    aw * bz - bw * az - (ax * by - ay * bx),
  ];
}

// The paper's pose difference ||log(a^-1 b)||^2 = (angle / 2)^2 (quaternion.unit_pose_distance).
export function poseDistance(a, b) {
  const [w, vx, vy, vz] = relative(a, b);
  const half = Math.atan2(Math.sqrt(vx * vx + vy * vy + vz * vz), Math.abs(w));
  return half * half;
}

// Swing and twist apart about the bone's +Y (quaternion.unit_swing_twist_distance).
export function swingTwistDistance(a, b, twistWeight) {
  const [w, vx, vy, vz] = relative(a, b);
  const twist = Math.atan2(Math.abs(vy), Math.abs(w));
  const swing = Math.atan2(Math.sqrt(vx * vx + vz * vz), Math.sqrt(w * w + vy * vy));
  return swing * swing + twistWeight * twist * twist;
}

// ratios.paper_ratios
export function paperRatios(d, threshold, fallback = "nearest") {
  const ratios = new Float64Array(d.length);
  let n = 0;
  let total = 0;
  for (const v of d) if (v <= threshold) { n += 1; total += v; }
  if (n === 0) {
    if (fallback === "nearest" && d.length) ratios[argmin(d)] = 1;
    return ratios;
  }
  for (let k = 0; k < d.length; k++) {
    if (d[k] > threshold) continue;
    ratios[k] = n === 1 ? 1 : total <= 0 ? 1 / n : (total - d[k]) / ((n - 1) * total);
  }
  return ratios;
}

// ratios._shepard: normalised ((C - D)_+ / (C D))^power over the entries within C = max(c, 2 D_min).
function shepard(d, threshold, power) {
  const ratios = new Float64Array(d.length);
  const nearest = Math.min(...d);
  const limit = Math.max(threshold, 2 * nearest);
  let exact = 0;
  for (const v of d) if (v <= limit && v <= 0) exact += 1;
  if (exact) {
    for (let k = 0; k < d.length; k++) if (d[k] <= limit && d[k] <= 0) ratios[k] = 1 / exact;
    return ratios;
  }
  let total = 0;
  for (let k = 0; k < d.length; k++) {
    if (d[k] <= limit) {
      ratios[k] = (Math.max(limit - d[k], 0) * (nearest / d[k])) ** power;
      total += ratios[k];
    }
  }
  if (total > 0) {
    for (let k = 0; k < d.length; k++) ratios[k] /= total;
    return ratios;
  }
  let similar = 0;
  for (const v of d) if (v <= limit) similar += 1;
  for (let k = 0; k < d.length; k++) ratios[k] = d[k] <= limit ? 1 / similar : 0;
  return ratios;
}

// ratios.smooth_ratios
export function smoothRatios(d, threshold, fallback = "nearest") {
  if (!d.length) return new Float64Array(0);
  const ratios = shepard(d, threshold, 2);
  if (fallback === "rest") {
    const fade = Math.min(Math.max(2 - Math.min(...d) / threshold, 0), 1);
    for (let k = 0; k < ratios.length; k++) ratios[k] *= fade;
  }
  return ratios;
}

// ratios.fitted_ratios: the rest pose as one more example, whose share goes to no morph.
export function fittedRatios(d, restDistance, threshold, power = 2) {
  return shepard([...d, restDistance], threshold, power).subarray(0, d.length);
}

function argmin(values) {
  let best = 0;
  for (let k = 1; k < values.length; k++) if (values[k] < values[best]) best = k;
  return best;
}

const IDENTITY = [1, 0, 0, 0];

// The database of one garment (the extras object), evaluated all joints at once.
export class KimonoDatabase {
  constructor(schema) {
    if (!schema || schema.schema !== SCHEMA) throw new TypeError("not a kimono-database extras object");
    if (schema.version !== VERSION) throw new TypeError(`kimono-database version ${schema.version} is not ${VERSION}`);
    if (!MODES.includes(schema.mode)) throw new TypeError(`mode ${schema.mode} is not one of ${MODES}`);
    if (!FALLBACKS.includes(schema.fallback)) throw new TypeError(`fallback ${schema.fallback} is not one of ${FALLBACKS}`);
    this.mode = schema.mode;
    this.fallback = schema.fallback;
    this.joints = schema.joints.map((j) => ({ ...j, members: [] }));
    const byName = new Map(this.joints.map((j) => [j.name, j]));
    this.targets = schema.targets.map((t, index) => {
      const joint = byName.get(t.joint);
      if (!joint) throw new TypeError(`target ${t.name} names joint ${t.joint}, which is not in the database`);
      joint.members.push(index);
      return { ...t, rotation: unit(t.rotation) };
    });
  }

  distance(joint, q, e) {
    return joint.distance === "swing_twist" ? swingTwistDistance(q, e, joint.twist_weight) : poseDistance(q, e);
  }

  // rotations: joint name -> [w, x, y, z] (a joint left out is at rest). Per target, in the
  // database's order: {distances, ratios}.
  evaluate(rotations) {
    const distances = new Float64Array(this.targets.length);
    const ratios = new Float64Array(this.targets.length);
    for (const joint of this.joints) {
      if (!joint.members.length) continue;
      const q = unit(rotations[joint.name] ?? IDENTITY);
      const d = joint.members.map((k) => this.distance(joint, q, this.targets[k].rotation));
      let r;
      if (this.mode === "paper") r = paperRatios(d, joint.threshold, this.fallback);
      else if (this.mode === "smooth") r = smoothRatios(d, joint.threshold, this.fallback);
      else r = fittedRatios(d, this.distance(joint, q, IDENTITY), joint.threshold, joint.power ?? 2);
      joint.members.forEach((k, i) => { distances[k] = d[i]; ratios[k] = r[i]; });
    }
    return { distances, ratios };
  }
}

// three.js's PropertyBinding.sanitizeNodeName: how GLTFLoader names nodes ("upper_arm.L" -> "upper_armL").
export function sanitizeNodeName(name) {
  return name.replace(/\s/g, "_").replace(/[[\]\.:\/]/g, "");
}

// Hamilton product of [w, x, y, z] quaternions.
function multiply(a, b) {
  const [aw, ax, ay, az] = a;
  const [bw, bx, by, bz] = b;
  return [aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
          aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw];
}

// Drives a loaded glTF scene's garment live: construct it before any animation moves the
// bones (their rotations then are the rest the joints are measured from), call update() each
// frame after the skeleton is posed.
export class KimonoDriver {
  constructor(root, { findNode } = {}) {
    const find = findNode ?? ((name) => root.getObjectByName(name) ?? root.getObjectByName(sanitizeNodeName(name)));
    this.garment = null;
    root.traverse((object) => { if (!this.garment && object.userData?.kimono_database) this.garment = object; });
    if (!this.garment) throw new TypeError("no node with extras.kimono_database in the scene");
    this.database = new KimonoDatabase(this.garment.userData.kimono_database);
    this.meshes = [];
    this.garment.traverse((object) => { if (object.morphTargetInfluences) this.meshes.push(object); });
    if (!this.meshes.length) throw new TypeError(`${this.garment.name} has no morph targets`);
    this.bones = this.database.joints.filter((joint) => joint.members.length).map((joint) => {
      const bone = find(joint.bone);
      if (!bone) throw new TypeError(`joint ${joint.name}: no node ${joint.bone} in the scene`);
      const q = bone.quaternion;
      return { joint, bone, restInverse: [q.w, -q.x, -q.y, -q.z] };
    });
    this.rotations = {};
    this.last = null;
  }

  // The joints' rotations relative to rest, [w, x, y, z]: rest^-1 * current.
  read() {
    for (const { joint, bone, restInverse } of this.bones) {
      const q = bone.quaternion;
      this.rotations[joint.name] = multiply(restInverse, [q.w, q.x, q.y, q.z]);
    }
    return this.rotations;
  }

  update() {
    const result = this.database.evaluate(this.read());
    for (const mesh of this.meshes) {
      const influences = mesh.morphTargetInfluences;
      this.database.targets.forEach((target, k) => { influences[target.morph] = result.ratios[k]; });
    }
    this.last = result;
    return result;
  }
}
