// Which way a character faces, from its skeleton: the viewer places its camera in front of the
// character from this, whatever way the export turned it (glTF's "front is +Z" is a convention
// that Blender's exporter, a rig or a capture need not follow). Pure: joint names and
// world positions in, a horizontal unit vector out; glTF's +Y is up.

// The side a joint's name gives ("L" or "R") and the name with the side taken out, so that
// "LeftArm" and "RightArm", "upper_arm.L" and "upper_arm.R", "Bip01 L UpperArm" and
// "Bip01 R UpperArm", "LHipJoint" and "RHipJoint" pair up. Null when the name gives no side.
export function sideOf(name) {
  const lower = name.toLowerCase();
  for (const [word, side] of [["left", "L"], ["right", "R"]]) {
    const at = lower.indexOf(word);
    if (at >= 0) return { side, key: `${lower.slice(0, at)}*${lower.slice(at + word.length)}` };
  }
  const letter = /^(.*[._\- :])([LlRr])$/.exec(name)  // "upper_arm.L", "thigh_R"
    ?? /^()([LlRr])([._\- :].*)$/.exec(name)  // "L_Arm", "r.hand"
    ?? /^(.*[._\- :])([LlRr])([._\- :].*)$/.exec(name)  // "Bip01 L UpperArm"
    ?? /^()([LR])([A-Z].*)$/.exec(name);  // CMU's "LThumb", "RHipJoint"
  if (!letter) return null;
  return { side: letter[2].toUpperCase(), key: `${letter[1]}*${letter[3] ?? ""}`.toLowerCase() };
}

function horizontal([x, , z]) {
  const n = Math.hypot(x, z);
  return n > 1e-9 ? [x / n, 0, z / n] : null;
}

// joints: [{name, position: [x, y, z], parent: name or null}] in world space at one frame.
// Returns {forward: [x, 0, z], from}: from the left and right joints (left minus right, turned a
// quarter about up: a character whose left is +X faces +Z), from the toes (each toe joint less
// the joint it hangs from), both when they agree, the toes when they do not (a mirrored rig
// names its sides the other way round; toes point forward on every body), else glTF's +Z.
export function characterFacing(joints) {
  const byName = new Map(joints.map((j) => [j.name, j]));
  const sides = new Map();  // key -> {L: position, R: position}
  for (const joint of joints) {
    const found = sideOf(joint.name);
    if (!found) continue;
    const pair = sides.get(found.key) ?? {};
    pair[found.side] ??= joint.position;
    sides.set(found.key, pair);
  }
  const left = [0, 0, 0];
  for (const { L, R } of sides.values()) {
    if (L && R) for (let i = 0; i < 3; i++) left[i] += L[i] - R[i];
  }
  const fromSides = horizontal([-left[2], 0, left[0]]);
  const toes = [0, 0, 0];
  for (const joint of joints) {
    const parent = joint.parent && byName.get(joint.parent);
    if (!/toe/i.test(joint.name) || !parent || /toe/i.test(parent.name)) continue;
    for (let i = 0; i < 3; i++) toes[i] += joint.position[i] - parent.position[i];
  }
  const fromToes = horizontal(toes);
  if (fromSides && fromToes) {
    const agree = fromSides[0] * fromToes[0] + fromSides[2] * fromToes[2] >= 0;
    if (agree) return { forward: horizontal([fromSides[0] + fromToes[0], 0, fromSides[2] + fromToes[2]]) ?? fromToes,
                        from: "its left and right joints and its toes" };
    return { forward: fromToes, from: "its toes (its left and right joints' names say otherwise)" };
  }
  if (fromSides) return { forward: fromSides, from: "its left and right joints" };
  if (fromToes) return { forward: fromToes, from: "its toes" };
  return { forward: [0, 0, 1], from: "glTF's front, +Z (no joint gives a side or a toe)" };
}
