// The JavaScript runtime's math against the one table of ratio cases (tests/ratio_cases.json,
// written by kimono_lab.ratio_cases): every row, so every mode, fallback, distance and edge case;
// and its three.js glue on a stand-in scene. Run with `node --test tests/web/`.
import { test } from "node:test";
import assert from "node:assert/strict";
import { KimonoDatabase, KimonoDriver, poseDistance, sanitizeNodeName, swingTwistDistance, unit } from "../../web/kimono-runtime.js";
import { cases, rows, schemaOf } from "./ratio_cases.mjs";

for (const row of rows) {
  test(`${row.mode} / ${row.fallback} / ${row.distance}: ${row.name}`, () => {
    const { distances, ratios } = new KimonoDatabase(schemaOf(row)).evaluate(row.rotations);
    assert.equal(ratios.length, row.ratios.length);
    row.ratios.forEach((r, k) => assert.ok(Math.abs(r - ratios[k]) <= 1e-12, `ratio ${k}: ${ratios[k]}, not ${r}`));
    row.distances.forEach((d, k) => assert.ok(Math.abs(d - distances[k]) <= 1e-12, `distance ${k}: ${distances[k]}, not ${d}`));
  });
}

test("distances: a pure swing is the paper's, a twist counts by its weight", () => {
  const swing = unit([Math.cos(0.3), 0, 0, Math.sin(0.3)]);  // 0.6 rad about Z: the bone (+Y) swings
  const twist = unit([Math.cos(0.3), 0, Math.sin(0.3), 0]);  // 0.6 rad about the bone
  assert.ok(Math.abs(poseDistance([1, 0, 0, 0], swing) - 0.09) < 1e-12);
  assert.ok(Math.abs(swingTwistDistance([1, 0, 0, 0], swing, 0.1) - 0.09) < 1e-12);
  assert.ok(Math.abs(swingTwistDistance([1, 0, 0, 0], twist, 0.1) - 0.009) < 1e-12);
  assert.throws(() => unit([0, 0, 0, 0]), RangeError);
});

test("a schema of another kind or version is refused", () => {
  const schema = cases[0].schema;
  assert.throws(() => new KimonoDatabase({ ...schema, schema: "other" }), /not a kimono-database/);
  assert.throws(() => new KimonoDatabase({ ...schema, version: 2 }), /version 2/);
  assert.throws(() => new KimonoDatabase({ ...schema, mode: "magic" }), /mode: one of paper, smooth, fitted is needed, got "magic"/);
});

test("node names as three.js's GLTFLoader gives them", () => {
  assert.equal(sanitizeNodeName("upper_arm.L"), "upper_armL");
  assert.equal(sanitizeNodeName("Bip01 L UpperArm"), "Bip01_L_UpperArm");
  assert.equal(sanitizeNodeName("mixamorig:LeftArm"), "mixamorigLeftArm");
});

// A stand-in for a loaded three.js scene: objects with name, quaternion {x, y, z, w},
// userData, morphTargetInfluences, traverse and getObjectByName.
function object(name, extra = {}) {
  const o = { name, children: [], userData: {}, quaternion: { x: 0, y: 0, z: 0, w: 1 }, ...extra };
  o.traverse = (f) => { f(o); o.children.forEach((c) => c.traverse(f)); };
  o.getObjectByName = (n) => { let found; o.traverse((x) => { if (!found && x.name === n) found = x; }); return found; };
  return o;
}

test("the driver reads each bone relative to its rest and sets the morph weights", () => {
  const c = cases.find((x) => x.mode === "paper" && x.fallback === "nearest" && x.distance === "rotation");
  const root = object("Scene");
  const arm = object("LeftArm", { quaternion: { x: 0.1, y: 0.2, z: 0.3, w: 0.927 } });  // a rest that is not identity
  const fore = object("LeftForeArm");
  const mesh = object("Garment", { morphTargetInfluences: new Array(c.schema.targets.length).fill(0) });
  mesh.userData.kimono_database = c.schema;
  root.children.push(arm, fore, mesh);
  const driver = new KimonoDriver(root);
  // Pose the arm at an example's rotation on top of its rest: that example takes it all.
  const example = c.schema.targets[1];
  const rest = [arm.quaternion.w, arm.quaternion.x, arm.quaternion.y, arm.quaternion.z];
  const [w, x, y, z] = example.rotation;
  const posed = [rest[0] * w - rest[1] * x - rest[2] * y - rest[3] * z, rest[0] * x + rest[1] * w + rest[2] * z - rest[3] * y,
                 rest[0] * y - rest[1] * z + rest[2] * w + rest[3] * x, rest[0] * z + rest[1] * y - rest[2] * x + rest[3] * w];
  const n = Math.hypot(...rest);
  Object.assign(arm.quaternion, { w: posed[0] / n, x: posed[1] / n, y: posed[2] / n, z: posed[3] / n });
  driver.update();
  assert.ok(Math.abs(mesh.morphTargetInfluences[example.morph] - 1) < 1e-9);
  assert.throws(() => new KimonoDriver(object("Empty")), /no node with extras.kimono_database/);
});
