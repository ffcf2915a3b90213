// The viewer's facing (web/facing.js): a skeleton built facing +Z, turned about up by any angle
// and named in any of the common ways, faces where it was turned.
import { test } from "node:test";
import assert from "node:assert/strict";
import { characterFacing, sideOf } from "../../web/facing.js";

const NAMINGS = {
  cmu: (side, part) => ({ arm: `${side}Arm`, hand: `${side}Hand`, thigh: `${side}UpLeg`, foot: `${side}Foot`, toe: `${side}ToeBase` })[part],
  blender: (side, part) => `${({ arm: "upper_arm", hand: "hand", thigh: "thigh", foot: "foot", toe: "toe" })[part]}.${side[0]}`,
  mixamo: (side, part) => `mixamorig:${side}${({ arm: "Arm", hand: "Hand", thigh: "UpLeg", foot: "Foot", toe: "ToeBase" })[part]}`,
  biped: (side, part) => `Bip01 ${side[0]} ${({ arm: "UpperArm", hand: "Hand", thigh: "Thigh", foot: "Foot", toe: "Toe0" })[part]}`,
};

// Facing +Z (its left at +X), then turned by ``angle`` about +Y; arms in an A pose.
function skeleton(naming, angle, { toes = true, sides = true } = {}) {
  const turn = ([x, y, z]) => [x * Math.cos(angle) + z * Math.sin(angle), y, -x * Math.sin(angle) + z * Math.cos(angle)];
  const joints = [{ name: "Hips", position: turn([0, 1, 0.02]), parent: null }];
  for (const [side, sign] of [["Left", 1], ["Right", -1]]) {
    const name = (part) => (sides ? NAMINGS[naming](side, part) : `${part}${sign > 0 ? "One" : "Two"}`);
    joints.push({ name: name("arm"), position: turn([0.2 * sign, 1.45, 0]), parent: "Hips" },
                { name: name("hand"), position: turn([0.45 * sign, 0.95, 0.05]), parent: name("arm") },
                { name: name("thigh"), position: turn([0.1 * sign, 0.95, 0]), parent: "Hips" },
                { name: name("foot"), position: turn([0.12 * sign, 0.08, -0.02]), parent: name("thigh") });
    if (toes) joints.push({ name: name("toe"), position: turn([0.15 * sign, 0.02, 0.11]), parent: name("foot") });
  }
  return joints;
}

function near(forward, angle, what) {
  const cos = forward[0] * Math.sin(angle) + forward[2] * Math.cos(angle);
  assert.ok(cos > 0.99 && Math.abs(forward[1]) < 1e-12, `${what}: forward ${forward}, expected about [${Math.sin(angle)}, 0, ${Math.cos(angle)}]`);
}

test("faces where it was turned, whatever the naming", () => {
  for (const naming of Object.keys(NAMINGS)) {
    for (let angle = -Math.PI; angle < Math.PI; angle += Math.PI / 7) {
      near(characterFacing(skeleton(naming, angle)).forward, angle, `${naming} at ${angle}`);
      near(characterFacing(skeleton(naming, angle, { toes: false })).forward, angle, `${naming} without toes at ${angle}`);
      near(characterFacing(skeleton(naming, angle, { sides: false })).forward, angle, `${naming} by its toes at ${angle}`);
    }
  }
});

test("sides that name the other way round give way to the toes", () => {
  const mirrored = skeleton("cmu", 0.4).map((j) => ({ ...j, name: j.name.replace(/^(Left|Right)/, (s) => (s === "Left" ? "Right" : "Left")),
                                                        parent: j.parent?.replace(/^(Left|Right)/, (s) => (s === "Left" ? "Right" : "Left")) }));
  const { forward, from } = characterFacing(mirrored);
  near(forward, 0.4, "mirrored");
  assert.match(from, /toes/);
});

test("nothing to tell by: glTF's front", () => {
  const { forward, from } = characterFacing([{ name: "Root", position: [0, 0, 0], parent: null }, { name: "Spine", position: [0, 1, 0], parent: "Root" }]);
  assert.deepEqual(forward, [0, 0, 1]);
  assert.match(from, /\+Z/);
});

test("names give their side, or none", () => {
  assert.deepEqual(sideOf("LeftArm"), { side: "L", key: "*arm" });
  assert.deepEqual(sideOf("upper_arm.R"), { side: "R", key: "upper_arm.*" });
  assert.deepEqual(sideOf("LHipJoint"), { side: "L", key: "*hipjoint" });
  assert.deepEqual(sideOf("Bip01 R Thigh"), { side: "R", key: "bip01 * thigh" });
  for (const name of ["Hips", "LowerBack", "Root", "Spine1", "Neck", "Head"]) assert.equal(sideOf(name), null, name);
});
