// The glTF extras reader against hostile databases: the databases of the ratio cases (tests/ratio_cases.json)
// with a field set to a wrong type, NaN, Infinity, a huge number or size, a name every object
// inherits, or taken away. The runtime either refuses the database with one KimonoDatabaseError
// naming the field, or accepts it and then evaluates to finite weights in [0, 1] (at most 1 a
// joint) without growing the mesh's morph weights. Deterministic (a seeded generator); each test
// has a time-out so that a hang fails instead of stalling the suite.
import { test } from "node:test";
import assert from "node:assert/strict";
import { KimonoDatabase, KimonoDatabaseError, KimonoDriver, LIMITS } from "../../web/kimono-runtime.js";
import { cases } from "./ratio_cases.mjs";
const LIMIT = { timeout: 120_000 };

function generator(seed) {
  let a = seed >>> 0;
  const next = () => {  // mulberry32
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  next.int = (n) => Math.floor(next() * n);
  next.pick = (values) => values[next.int(values.length)];
  next.normal = () => Math.sqrt(-2 * Math.log(1 - next())) * Math.cos(2 * Math.PI * next());
  return next;
}

const INHERITED = ["constructor", "toString", "__proto__", "hasOwnProperty", "valueOf", "isPrototypeOf"];
// Through JSON.parse, so that "__proto__" is a key of its own as in a parsed glTF, not the prototype.
const clone = (value) => JSON.parse(JSON.stringify(value));
const HOSTILE = [
  NaN, Infinity, -Infinity, -1, 0, -0, 1e-320, 1e308, 1e9, 2 ** 53, 1.5, 100.5, 1e6 + 1, "1", "", "x".repeat(5000), null,
  undefined, true, {}, [], [1, 2, 3], [NaN, 0, 0, 0], [0, 0, 0, 0], [1e13, 0, 0, 0], ["1", 0, 0, 0], ...INHERITED,
  () => 1, Object.create(null), new Array(3_000_000), { length: 4, 0: 1, 1: 0, 2: 0, 3: 0 },
];

function show(value) {
  try {
    return String(value).slice(0, 30);
  } catch {
    return typeof value;  // an object without a prototype has no string form
  }
}

// One mutation of a database, in place; returns what it did (for the failure message).
function mutate(rng, schema) {
  const kind = rng.int(8);
  const value = rng.pick(HOSTILE);
  // After an earlier mutation a list or an entry may not be one any more: a stand-in then.
  const entry = (values) => {
    const found = Array.isArray(values) && values.length ? values[rng.int(values.length)] : null;
    return found !== null && typeof found === "object" && !Array.isArray(found) ? found : { rotation: [] };
  };
  const joint = entry(schema.joints);
  const target = entry(schema.targets);
  if (!Array.isArray(target.rotation)) target.rotation = [];
  if (kind === 0) {
    const key = rng.pick(["name", "bone", "threshold", "power", "distance", "twist_weight", ...INHERITED]);
    joint[key] = value;
    return `joint ${key} = ${show(value)}`;
  }
  if (kind === 1) {
    const key = rng.pick(["name", "joint", "morph", "rotation", ...INHERITED]);
    target[key] = value;
    return `target ${key} = ${show(value)}`;
  }
  if (kind === 2) {
    const key = rng.pick(["schema", "version", "mode", "fallback", "rotation_order", "joints", "targets"]);
    schema[key] = value;
    return `schema ${key} = ${show(value)}`;
  }
  if (kind === 3) {
    const i = rng.int(4);
    target.rotation[i] = value;
    return `rotation[${i}] = ${show(value)}`;
  }
  if (kind === 4) {  // a joint renamed to a name every object has: its targets follow it
    const name = rng.pick(INHERITED);
    if (Array.isArray(schema.targets)) schema.targets.forEach((t) => { if (t?.joint === joint.name) t.joint = name; });
    joint.name = name;
    joint.bone = rng.pick(INHERITED);
    return `joint renamed ${name}`;
  }
  if (kind === 5) {
    const key = rng.pick(["threshold", "power", "distance", "twist_weight", "rotation", "morph", "joint"]);
    delete (key in joint ? joint : target)[key];
    return `deleted ${key}`;
  }
  if (kind === 6) {  // the far ends of what is allowed
    joint.threshold = rng.pick([LIMITS.threshold, 1e-300, 2.5, 1e3]);
    joint.power = rng.pick(LIMITS.power);
    joint.twist_weight = rng.pick(LIMITS.twistWeight);
    joint.distance = rng.pick(["rotation", "swing_twist"]);
    schema.mode = rng.pick(["paper", "smooth", "fitted"]);
    return `extremes ${joint.threshold} ${joint.power} ${joint.twist_weight}`;
  }
  target.morph = rng.pick([-1, 7, 1e9, 2 ** 31, 0.5, 6]);
  return `morph = ${target.morph}`;
}

function randomRotation(rng) {
  return [rng.normal(), rng.normal(), rng.normal(), rng.normal()].map((v) => v * rng.pick([1, 1e-3, 1e3]));
}

// Poses of every joint: at random, at an example's rotation, at rest, and as a Map or as an
// object parsed from JSON (where a joint called "__proto__" is a key of its own).
function poses(rng, database) {
  const out = [new Map(), {}];
  for (let i = 0; i < 4; i++) {
    const map = new Map();
    for (const joint of database.joints) {
      const example = joint.members.length ? database.targets[joint.members[rng.int(joint.members.length)]].rotation : null;
      map.set(joint.name, example && rng.int(2) ? example : randomRotation(rng));
    }
    out.push(map, JSON.parse(JSON.stringify(Object.fromEntries(map))));
  }
  return out;
}

function checkWeights(database, rotations, what) {
  const { distances, ratios } = database.evaluate(rotations);
  assert.equal(ratios.length, database.targets.length);
  for (const joint of database.joints) {
    let sum = 0;
    for (const k of joint.members) {
      assert.ok(Number.isFinite(distances[k]) && distances[k] >= 0, `${what}: distance ${distances[k]}`);
      assert.ok(Number.isFinite(ratios[k]) && ratios[k] >= 0 && ratios[k] <= 1 + 1e-12, `${what}: ratio ${ratios[k]}`);
      sum += ratios[k];
    }
    assert.ok(sum <= 1 + 1e-9, `${what}: joint ${joint.name}'s ratios add up to ${sum}`);
    if (joint.members.length && database.fallback === "nearest" && database.mode !== "fitted") {
      assert.ok(Math.abs(sum - 1) <= 1e-9, `${what}: joint ${joint.name}'s ratios add up to ${sum}, not 1`);
    }
  }
}

function checkRefusal(error, what) {
  assert.ok(error instanceof KimonoDatabaseError, `${what}: ${error?.name}: ${error?.message}`);
  assert.match(error.message, /^kimono_database(\.|\[|:)/, what);
  assert.ok(!error.message.includes("\n") && error.message.length < 400, `${what}: ${error.message}`);
}

test("hostile databases are refused with one error naming the field, or evaluate to bounded weights", LIMIT, () => {
  const rng = generator(37);
  let accepted = 0;
  let refused = 0;
  for (let n = 0; n < 3000; n++) {
    const schema = clone(rng.pick(cases).schema);
    const done = [mutate(rng, schema)];
    if (rng.int(3) === 0) done.push(mutate(rng, schema));
    const what = done.join("; ");
    let database;
    try {
      database = new KimonoDatabase(schema, { morphCount: 7 });
    } catch (error) {
      checkRefusal(error, what);
      refused += 1;
      continue;
    }
    accepted += 1;
    for (const rotations of poses(rng, database)) checkWeights(database, rotations, what);
  }
  // Both outcomes are exercised: the generator is not refusing (or accepting) everything.
  assert.ok(accepted > 300 && refused > 300, `accepted ${accepted}, refused ${refused}`);
});

test("each kind of bad field is refused by name", () => {
  const schema = cases.find((c) => c.mode === "fitted").schema;
  const bad = [
    [(s) => { delete s.joints[0].threshold; }, /joints\[0\]\.threshold: a number .* got nothing/],
    [(s) => { s.joints[0].threshold = "0.05"; }, /joints\[0\]\.threshold: .* got "0\.05"/],
    [(s) => { s.joints[1].threshold = 0; }, /joints\[1\]\.threshold/],
    [(s) => { s.joints[0].power = 1e9; }, /joints\[0\]\.power: a number from 0\.05 to 100 is needed, got 1000000000/],
    [(s) => { s.joints[0].twist_weight = -1; }, /joints\[0\]\.twist_weight/],
    [(s) => { s.joints[0].distance = "toString"; }, /joints\[0\]\.distance/],
    [(s) => { s.joints = { length: 2 }; }, /joints: a list is needed/],
    [(s) => { s.targets = new Array(LIMITS.targets + 1); }, /targets: 1000001 entries, more than the 1000000 allowed/],
    [(s) => { s.targets[2].morph = 1e9; }, /targets\[2\]\.morph: a morph target index from 0 to 6 is needed, got 1000000000/],
    [(s) => { s.targets[2].morph = 7; }, /targets\[2\]\.morph/],
    [(s) => { s.targets[3].rotation = [1, 0, 0]; }, /targets\[3\]\.rotation: a rotation \[w, x, y, z\] is needed, got a list of 3/],
    [(s) => { s.targets[3].rotation[1] = NaN; }, /targets\[3\]\.rotation\[1\]: .* got NaN/],
    [(s) => { s.targets[3].rotation = [0, 0, 0, 0]; }, /targets\[3\]\.rotation: a rotation of length 0/],
    [(s) => { s.targets[0].joint = "constructor"; }, /targets\[0\]\.joint: .* names joint constructor, which is not in the database/],
    [(s) => { s.joints[0].name = 7; }, /joints\[0\]\.name: a name of 1 to 1024 characters is needed, got 7/],
    [(s) => { s.rotation_order = "xyzw"; }, /rotation_order/],
  ];
  for (const [change, message] of bad) {
    const copy = clone(schema);
    change(copy);
    assert.throws(() => new KimonoDatabase(copy, { morphCount: 7 }), (error) => {
      checkRefusal(error, String(message));
      assert.match(error.message, message);
      return true;
    });
  }
});

test("joints named as every object's keys are read as any other name", () => {
  for (const c of cases) {
    const original = new KimonoDatabase(c.schema);
    const renamed = clone(c.schema);
    const names = new Map(renamed.joints.map((j, i) => [j.name, INHERITED[i % INHERITED.length]]));
    renamed.joints.forEach((j) => { j.name = names.get(j.name); });
    renamed.targets.forEach((t) => { t.joint = names.get(t.joint); });
    const database = new KimonoDatabase(renamed);
    for (const frame of c.frames.slice(0, 10)) {
      const given = new Map(Object.entries(frame.rotations).map(([name, q]) => [names.get(name), q]));
      assert.deepEqual(database.evaluate(given).ratios, original.evaluate(frame.rotations).ratios);
      // As a parsed object: its own "__proto__" key counts, the inherited keys do not.
      assert.deepEqual(database.evaluate(JSON.parse(JSON.stringify(Object.fromEntries(given)))).ratios,
                       original.evaluate(frame.rotations).ratios);
    }
    // Not given, each is at rest, as the original's joints are when left out.
    assert.deepEqual(database.evaluate({}).ratios, original.evaluate({}).ratios);
  }
});

// One joint with ``count`` examples at random.
function manyExamples(count, mode, rng, joint = {}) {
  const targets = [];
  for (let i = 0; i < count; i++) targets.push({ name: `t${i}`, joint: "J", morph: i, rotation: randomRotation(rng) });
  return { schema: "kimono-database", version: 1, mode, fallback: "nearest", rotation_order: "wxyz",
           joints: [{ name: "J", bone: "B", threshold: 0.05, power: 2, distance: "rotation", twist_weight: 0.25, ...joint }],
           targets };
}

test("200,000 examples of one joint evaluate in every mode (no spread onto the call stack)", LIMIT, () => {
  const rng = generator(200);
  for (const mode of ["paper", "smooth", "fitted"]) {
    const database = new KimonoDatabase(manyExamples(200_000, mode, rng));
    for (const rotations of [{}, { J: randomRotation(rng) }, { J: database.targets[5].rotation }]) {
      checkWeights(database, rotations, mode);
    }
  }
});

test("a wide reach to the highest power gives the math's weights, not NaN", () => {
  // Threshold 10^6 and power 100, both allowed: each Shepard weight (C - D)^100 (D_min / D)^100
  // overflows. Within a reach this wide C - D is C to a few parts in 10^6, so the ratios are
  // those of D^-100, computed here in logarithms.
  const rng = generator(100);
  for (let n = 0; n < 50; n++) {
    const schema = manyExamples(6, "fitted", rng, { threshold: LIMITS.threshold, power: LIMITS.power[1] });
    const database = new KimonoDatabase(schema);
    const q = randomRotation(rng);
    const { distances, ratios } = database.evaluate({ J: q });
    const every = [...distances, restDistance(q)];  // fitted: the rest pose is one more example
    const logs = every.map((d) => -100 * Math.log(d));
    const top = Math.max(...logs);
    const total = logs.reduce((s, l) => s + Math.exp(l - top), 0);
    ratios.forEach((r, k) => {
      const expected = Math.exp(logs[k] - top) / total;
      assert.ok(Number.isFinite(r) && Math.abs(r - expected) <= 1e-3 * Math.max(expected, 1e-300) + 1e-12, `${r} vs ${expected}`);
    });
  }
});

// The pose difference from rest, (angle / 2)^2, of a rotation given off unit length.
function restDistance(q) {
  const n = Math.hypot(...q);
  const half = Math.atan2(Math.hypot(q[1], q[2], q[3]) / n, Math.abs(q[0]) / n);
  return half * half;
}

// A stand-in for a loaded three.js scene (as in runtime.test.mjs).
function object(name, extra = {}) {
  const o = { name, children: [], userData: {}, quaternion: { x: 0, y: 0, z: 0, w: 1 }, ...extra };
  o.traverse = (f) => { f(o); o.children.forEach((c) => c.traverse(f)); };
  o.getObjectByName = (n) => { let found; o.traverse((x) => { if (!found && x.name === n) found = x; }); return found; };
  return o;
}

test("through the driver: a hostile database never grows the mesh's weights nor sets NaN", LIMIT, () => {
  const rng = generator(8);
  for (let n = 0; n < 600; n++) {
    const schema = clone(rng.pick(cases).schema);
    const what = mutate(rng, schema);
    const root = object("Scene");
    const bones = new Set(Array.isArray(schema.joints) ? schema.joints.map((j) => (typeof j?.bone === "string" ? j.bone : "none")) : []);
    for (const name of bones) {
      const q = randomRotation(rng);
      const r = Math.hypot(...q);
      root.children.push(object(name, { quaternion: { w: q[0] / r, x: q[1] / r, y: q[2] / r, z: q[3] / r } }));
    }
    const mesh = object("Garment", { morphTargetInfluences: new Array(7).fill(0) });
    mesh.userData.kimono_database = schema;
    root.children.push(mesh);
    let driver;
    try {
      driver = new KimonoDriver(root);
    } catch (error) {
      if (!(error instanceof KimonoDatabaseError)) assert.match(error.message, /^joint .*: no node/, what);
      continue;
    }
    driver.update();
    assert.equal(mesh.morphTargetInfluences.length, 7, what);
    mesh.morphTargetInfluences.forEach((w) => assert.ok(Number.isFinite(w) && w >= 0 && w <= 1 + 1e-12, `${what}: ${w}`));
  }
});
