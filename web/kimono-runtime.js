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
  const nearest = minimum(d);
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
  if (total > 0 && total < Infinity) {
    for (let k = 0; k < d.length; k++) ratios[k] /= total;
    return ratios;
  }
  // A wide reach to a high power (each weight is at most C^power) overflows: the same weights
  // relative to the largest, in logarithms, so that Infinity / Infinity never makes NaN.
  if (total === Infinity) return shepardLogarithmic(d, limit, nearest, power, ratios);
  let similar = 0;
  for (const v of d) if (v <= limit) similar += 1;
  for (let k = 0; k < d.length; k++) ratios[k] = d[k] <= limit ? 1 / similar : 0;
  return ratios;
}

function shepardLogarithmic(d, limit, nearest, power, ratios) {
  let largest = -Infinity;
  for (let k = 0; k < d.length; k++) {
    ratios[k] = d[k] <= limit ? power * Math.log(Math.max(limit - d[k], 0) * (nearest / d[k])) : -Infinity;
    if (ratios[k] > largest) largest = ratios[k];
  }
  let total = 0;
  for (let k = 0; k < d.length; k++) { ratios[k] = Math.exp(ratios[k] - largest); total += ratios[k]; }
  for (let k = 0; k < d.length; k++) ratios[k] /= total;
  return ratios;
}

// ratios.smooth_ratios
export function smoothRatios(d, threshold, fallback = "nearest") {
  if (!d.length) return new Float64Array(0);
  const ratios = shepard(d, threshold, 2);
  if (fallback === "rest") {
    const fade = Math.min(Math.max(2 - minimum(d) / threshold, 0), 1);
    for (let k = 0; k < ratios.length; k++) ratios[k] *= fade;
  }
  return ratios;
}

// ratios.fitted_ratios: the rest pose as one more example, whose share goes to no morph.
export function fittedRatios(d, restDistance, threshold, power = 2) {
  const every = new Float64Array(d.length + 1);
  every.set(d);
  every[d.length] = restDistance;
  return shepard(every, threshold, power).subarray(0, d.length);
}

function argmin(values) {
  let best = 0;
  for (let k = 1; k < values.length; k++) if (values[k] < values[best]) best = k;
  return best;
}

// The least value, in a loop: Math.min(...values) spreads every value onto the call stack,
// which a database of a few hundred thousand examples overflows.
function minimum(values) {
  let least = Infinity;
  for (const v of values) if (v < least) least = v;
  return least;
}

const IDENTITY = [1, 0, 0, 0];
export const DISTANCES = ["rotation", "swing_twist"];

// What a database may hold, checked once when it is loaded so that evaluating it is bounded in
// time and memory and its weights are finite. The number ranges are the add-on's own
// (kimono_addon/core/limits.py: a power of 0.05 to 100, a twist weight of 0 to 100, a
// threshold above 0 up to 10^6, rotations within ±10^12); the sizes are far beyond any garment.
export const LIMITS = Object.freeze({
  joints: 10_000,
  targets: 1_000_000,
  morphs: 1_000_000,  // a morph index is below this (below the mesh's morph targets when known)
  nameLength: 1024,
  threshold: 1e6,
  power: [0.05, 100],
  twistWeight: [0, 100],
  rotation: 1e12,
});

// A database that cannot be used: the message names the field, as "joints[2].threshold".
export class KimonoDatabaseError extends Error {
  constructor(field, message) {
    super(`kimono_database${field ? (field.startsWith("[") ? "" : ".") + field : ""}: ${message}`);
    this.name = "KimonoDatabaseError";
    this.field = field;
  }
}

function describe(value) {
  if (value === undefined) return "nothing";
  if (value === null || typeof value === "number" || typeof value === "boolean") return String(value);
  if (typeof value === "string") return JSON.stringify(value.length > 40 ? `${value.slice(0, 40)}...` : value);
  if (Array.isArray(value)) return `a list of ${value.length}`;
  return typeof value === "object" ? "an object" : `a ${typeof value}`;
}

// A field of a JSON object, only if the object itself holds it: every object inherits keys such
// as "constructor" and "toString", which a plain `object[key]` would return.
function own(object, key) {
  return Object.hasOwn(object, key) ? object[key] : undefined;
}

function isRecord(value) {
  return value !== null && typeof value === "object" && !Array.isArray(value);
}

function text(value, field) {
  if (typeof value !== "string" || !value.length || value.length > LIMITS.nameLength) {
    throw new KimonoDatabaseError(field, `a name of 1 to ${LIMITS.nameLength} characters is needed, got ${describe(value)}`);
  }
  return value;
}

function number(value, field, low, high, { lowIncluded = true } = {}) {
  const fits = typeof value === "number" && Number.isFinite(value) && (lowIncluded ? value >= low : value > low) && value <= high;
  if (!fits) {
    throw new KimonoDatabaseError(field, `a number from ${low}${lowIncluded ? "" : " (not included)"} to ${high} is needed, `
                                  + `got ${describe(value)}`);
  }
  return value;
}

function list(value, field, most) {
  if (!Array.isArray(value)) throw new KimonoDatabaseError(field, `a list is needed, got ${describe(value)}`);
  if (value.length > most) throw new KimonoDatabaseError(field, `${value.length} entries, more than the ${most} allowed`);
  return value;
}

function record(value, field) {
  if (!isRecord(value)) throw new KimonoDatabaseError(field, `an object is needed, got ${describe(value)}`);
  return value;
}

function choice(value, field, choices) {
  if (!choices.includes(value)) throw new KimonoDatabaseError(field, `one of ${choices.join(", ")} is needed, got ${describe(value)}`);
  return value;
}

function exampleRotation(value, field) {
  if (!Array.isArray(value) || value.length !== 4) {
    throw new KimonoDatabaseError(field, `a rotation [w, x, y, z] is needed, got ${describe(value)}`);
  }
  value.forEach((v, i) => number(v, `${field}[${i}]`, -LIMITS.rotation, LIMITS.rotation));
  const n = Math.hypot(...value);  // four values: a fixed-size spread
  if (!(n >= 1e-12)) throw new KimonoDatabaseError(field, "a rotation of length 0 is not a rotation");
  return unit(value);
}

// A joint's rotation as evaluate() is given it: four finite numbers (a typed array too).
function poseRotation(value, name) {
  if (value === undefined || value === null) return IDENTITY;
  if (!(Array.isArray(value) || ArrayBuffer.isView(value)) || value.length !== 4
      || !Array.prototype.every.call(value, (v) => typeof v === "number")) {
    throw new RangeError(`joint ${name}: not a rotation [w, x, y, z]: ${describe(value)}`);
  }
  return unit(value);
}

// The database of one garment (the extras object), checked once here and then evaluated all
// joints at once. `morphCount`, when known, is how many morph targets the garment's mesh has:
// every target's morph index must be below it.
export class KimonoDatabase {
  constructor(schema, { morphCount = LIMITS.morphs } = {}) {
    if (!isRecord(schema) || own(schema, "schema") !== SCHEMA) {
      throw new KimonoDatabaseError("", "not a kimono-database extras object (its \"schema\" is not \"kimono-database\")");
    }
    const version = own(schema, "version");
    if (version !== VERSION) throw new KimonoDatabaseError("version", `version ${describe(version)} is not ${VERSION}`);
    this.mode = choice(own(schema, "mode"), "mode", MODES);
    this.fallback = choice(own(schema, "fallback"), "fallback", FALLBACKS);
    const order = own(schema, "rotation_order");
    if (order !== undefined && order !== "wxyz") throw new KimonoDatabaseError("rotation_order", `"wxyz" is needed, got ${describe(order)}`);
    const morphs = Math.min(morphCount, LIMITS.morphs);
    this.joints = list(own(schema, "joints"), "joints", LIMITS.joints).map((j, i) => {
      const at = `joints[${i}]`;
      record(j, at);
      const joint = {
        name: text(own(j, "name"), `${at}.name`),
        bone: text(own(j, "bone"), `${at}.bone`),
        threshold: number(own(j, "threshold"), `${at}.threshold`, 0, LIMITS.threshold, { lowIncluded: false }),
        power: number(own(j, "power") ?? 2, `${at}.power`, ...LIMITS.power),
        distance: choice(own(j, "distance") ?? "rotation", `${at}.distance`, DISTANCES),
        twist_weight: number(own(j, "twist_weight") ?? 0.25, `${at}.twist_weight`, ...LIMITS.twistWeight),
        members: [],
      };
      return joint;
    });
    // A joint named twice: the last one takes the targets, as in the Python core.
    const byName = new Map(this.joints.map((j) => [j.name, j]));
    this.targets = list(own(schema, "targets"), "targets", LIMITS.targets).map((t, index) => {
      const at = `targets[${index}]`;
      record(t, at);
      const name = text(own(t, "name"), `${at}.name`);
      const jointName = text(own(t, "joint"), `${at}.joint`);
      const joint = byName.get(jointName);
      if (!joint) throw new KimonoDatabaseError(`${at}.joint`, `target ${name} names joint ${jointName}, which is not in the database`);
      const morph = own(t, "morph");
      if (!(Number.isInteger(morph) && morph >= 0 && morph < morphs)) {
        throw new KimonoDatabaseError(`${at}.morph`, `a morph target index from 0 to ${morphs - 1} is needed, got ${describe(morph)}`);
      }
      const rotation = exampleRotation(own(t, "rotation"), `${at}.rotation`);
      joint.members.push(index);
      return { name, joint: jointName, morph, rotation };
    });
  }

  distance(joint, q, e) {
    return joint.distance === "swing_twist" ? swingTwistDistance(q, e, joint.twist_weight) : poseDistance(q, e);
  }

  // rotations: joint name -> [w, x, y, z], a Map or an object (only its own keys count: a joint
  // named "constructor" is at rest unless given); a joint left out is at rest. Per target, in
  // the database's order: {distances, ratios}.
  evaluate(rotations) {
    const given = rotations instanceof Map ? (name) => rotations.get(name) : (name) => own(rotations, name);
    const distances = new Float64Array(this.targets.length);
    const ratios = new Float64Array(this.targets.length);
    for (const joint of this.joints) {
      if (!joint.members.length) continue;
      const q = poseRotation(given(joint.name), joint.name);
      const d = joint.members.map((k) => this.distance(joint, q, this.targets[k].rotation));
      let r;
      if (this.mode === "paper") r = paperRatios(d, joint.threshold, this.fallback);
      else if (this.mode === "smooth") r = smoothRatios(d, joint.threshold, this.fallback);
      else r = fittedRatios(d, this.distance(joint, q, IDENTITY), joint.threshold, joint.power);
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
    this.meshes = [];
    this.garment.traverse((object) => { if (object.morphTargetInfluences) this.meshes.push(object); });
    if (!this.meshes.length) throw new TypeError(`${this.garment.name} has no morph targets`);
    // Checked against the mesh: a morph index past its morph targets would grow the weights
    // array instead of setting one.
    const morphCount = this.meshes.reduce((least, mesh) => Math.min(least, mesh.morphTargetInfluences.length), Infinity);
    this.database = new KimonoDatabase(this.garment.userData.kimono_database, { morphCount });
    this.bones = this.database.joints.filter((joint) => joint.members.length).map((joint) => {
      const bone = find(joint.bone);
      if (!bone) throw new TypeError(`joint ${joint.name}: no node ${joint.bone} in the scene`);
      const q = bone.quaternion;
      return { joint, bone, restInverse: [q.w, -q.x, -q.y, -q.z] };
    });
    this.rotations = new Map();
    this.last = null;
  }

  // The joints' rotations relative to rest, [w, x, y, z]: rest^-1 * current (a Map by joint name).
  read() {
    for (const { joint, bone, restInverse } of this.bones) {
      const q = bone.quaternion;
      this.rotations.set(joint.name, multiply(restInverse, [q.w, q.x, q.y, q.z]));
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
