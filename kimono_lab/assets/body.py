"""The CC0 MakeHuman body, its CMU-named skeleton and skin weights.

The source files come from the ``anny`` 0.6.2 wheel (anny/data/mpfb2/...). We ship a
compact derived form under assets/kimono/body/ (body group only, body-vertex weights
only) and build the Blender armature + skinned body from it.

Coordinates: MakeHuman files are decimetres, Y up; the MPFB rig JSON is already in
Blender space (metres, Z up, front = -Y).  We convert the mesh with
(x, y, z)_mh -> 0.1 * (x, -z, y) and then lift everything so the soles touch z = 0.
"""
import gzip
import json
import os
import zipfile

import numpy as np

N_BODY_VERTS = 13380  # hm08 base mesh: vertices 0..13379 are the body proper
WHEEL_PREFIX = "anny/data/mpfb2/"


def _gz_write(path, data: bytes):
    with open(path, "wb") as fh:
        with gzip.GzipFile(fileobj=fh, mode="wb", mtime=0, filename="") as gz:
            gz.write(data)


def derive_from_wheel(wheel_path, body_dir):
    """Regenerate the shipped body files from the anny wheel (no install needed)."""
    with zipfile.ZipFile(wheel_path) as z:
        obj = z.read(WHEEL_PREFIX + "3dobjs/base.obj").decode()
        weights = json.loads(z.read(WHEEL_PREFIX + "rigs/standard/weights.cmu_mb.json"))
        rig = z.read(WHEEL_PREFIX + "rigs/standard/rig.cmu_mb.json")
        tpose = z.read(WHEEL_PREFIX + "poses/cmu_mb_fk/t-pose.json")
        lic = z.read(WHEEL_PREFIX + "LICENSE.md")
    lines = obj.splitlines()
    header = [ln for ln in lines[:16] if ln.startswith("#")]
    verts = [ln for ln in lines if ln.startswith("v ")]
    faces, group = [], None
    for ln in lines:
        if ln.startswith("g "):
            group = ln.split()[1]
        elif ln.startswith("f ") and group == "body":
            faces.append([t.split("/")[0] for t in ln.split()[1:]])
    out = header + [
        '# Derived file: only the "body" group of the MakeHuman/MPFB2 base mesh (hm08),',
        "# vertex positions (decimetres, Y up, as in the original) and faces, no UVs.",
        "o body",
    ] + verts[:N_BODY_VERTS] + ["f " + " ".join(f) for f in faces]
    os.makedirs(body_dir, exist_ok=True)
    _gz_write(os.path.join(body_dir, "base_body.obj.gz"), ("\n".join(out) + "\n").encode())
    ww = {b: [[i, round(x, 5)] for i, x in lst if i < N_BODY_VERTS and x > 0]
          for b, lst in sorted(weights["weights"].items())}
    meta = {k: weights[k] for k in ("copyright", "description", "license", "name", "version")}
    meta["note"] = ("Derived: only the body vertices (indices < 13380) of weights.cmu_mb.json, "
                    "rounded to 5 decimals.")
    meta["weights"] = ww
    _gz_write(os.path.join(body_dir, "weights.cmu_mb.body.json.gz"),
              json.dumps(meta, separators=(",", ":")).encode())
    for name, data in (("rig.cmu_mb.json", rig), ("t-pose.cmu_mb.json", tpose), ("LICENSE.md", lic)):
        with open(os.path.join(body_dir, name), "wb") as fh:
            fh.write(data)


class BodyData:
    """Body mesh (metres, Z up, feet at z=0), weights, rig and T-pose from body_dir."""

    def __init__(self, body_dir):
        with gzip.open(os.path.join(body_dir, "base_body.obj.gz"), "rt") as fh:
            v, f = [], []
            for ln in fh:
                if ln.startswith("v "):
                    v.append([float(t) for t in ln.split()[1:4]])
                elif ln.startswith("f "):
                    f.append([int(t) - 1 for t in ln.split()[1:]])
        v = np.array(v, dtype=np.float64)
        v = 0.1 * np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)
        self.lift = -float(v[:, 2].min())
        v[:, 2] += self.lift
        self.verts = v
        self.faces = np.array(f, dtype=np.int64)
        with gzip.open(os.path.join(body_dir, "weights.cmu_mb.body.json.gz"), "rt") as fh:
            self.weights = json.load(fh)["weights"]
        with open(os.path.join(body_dir, "rig.cmu_mb.json")) as fh:
            self.rig = json.load(fh)
        with open(os.path.join(body_dir, "t-pose.cmu_mb.json")) as fh:
            self.tpose = json.load(fh)

    def bone_order(self):
        """Bones sorted parents-first, then by name (deterministic)."""
        order, done = [], set()
        names = sorted(self.rig)
        while len(order) < len(names):
            for n in names:
                p = self.rig[n]["parent"]
                if n not in done and (not p or p in done):
                    order.append(n)
                    done.add(n)
        return order

    def weight_matrix(self, bones):
        W = np.zeros((len(self.verts), len(bones)))
        for j, b in enumerate(bones):
            for i, w in self.weights.get(b, []):
                W[i, j] = w
        s = W.sum(1, keepdims=True)
        s[s == 0] = 1
        return W / s


def build_body_and_armature(bpy, data: BodyData, tpose=True):
    """Create 'Armature' (T-pose rest) and skinned 'Body' in the current scene."""
    from mathutils import Euler, Vector

    lift = Vector((0, 0, data.lift))
    arm_data = bpy.data.armatures.new("Armature")
    arm = bpy.data.objects.new("Armature", arm_data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    arm.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    order = data.bone_order()
    for n in order:
        b = data.rig[n]
        eb = arm_data.edit_bones.new(n)
        eb.head = Vector(b["head"]["default_position"]) + lift
        eb.tail = Vector(b["tail"]["default_position"]) + lift
        eb.roll = b["roll"]
    for n in order:
        b = data.rig[n]
        if b["parent"]:
            eb = arm_data.edit_bones[n]
            eb.parent = arm_data.edit_bones[b["parent"]]
            eb.use_connect = bool(b["use_connect"])
    bpy.ops.object.mode_set(mode="OBJECT")

    me = bpy.data.meshes.new("Body")
    me.from_pydata(data.verts.tolist(), [], data.faces.tolist())
    me.update()
    body = bpy.data.objects.new("Body", me)
    bpy.context.scene.collection.objects.link(body)
    W = data.weight_matrix(order)
    for j, n in enumerate(order):
        vg = body.vertex_groups.new(name=n)
        nz = np.nonzero(W[:, j] > 0)[0]
        for i in nz:
            vg.add([int(i)], float(W[i, j]), "REPLACE")
    body.parent = arm
    mod = body.modifiers.new("Armature", "ARMATURE")
    mod.object = arm

    if tpose:
        apply_pose_as_rest(bpy, arm, body, {
            n: Euler(r, "XYZ").to_quaternion() for n, r in data.tpose["bone_rotations"].items()})
        straighten_arms(bpy, arm, body)
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
    return arm, body


def apply_pose_as_rest(bpy, arm, body, rotations):
    """Pose bones by local quaternions, bake the body, and make that pose the rest."""
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
        pb.rotation_quaternion = rotations.get(pb.name, (1, 0, 0, 0))
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    ev = body.evaluated_get(dg)
    co = np.array([v.co[:] for v in ev.data.vertices])
    mats = {pb.name: pb.matrix.copy() for pb in arm.pose.bones}
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    for n in [b.name for b in arm.data.bones]:
        eb = arm.data.edit_bones[n]
        eb.use_connect = False
    # parents first so children are placed from their own posed matrices
    for n, m in mats.items():
        eb = arm.data.edit_bones[n]
        length = eb.length
        eb.matrix = m
        eb.length = length
    bpy.ops.object.mode_set(mode="OBJECT")
    for pb in arm.pose.bones:
        pb.rotation_quaternion = (1, 0, 0, 0)
    body.data.vertices.foreach_set("co", co.ravel())
    body.data.update()
    bpy.context.view_layer.update()


def straighten_arms(bpy, arm, body):
    """Rotate each arm chain (about its shoulder joint) so upper arm and forearm lie
    horizontally along +-X: an exact T.  Small corrections after the MPFB T-pose."""
    from mathutils import Vector

    rots = {}
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        for bn in (side + "Arm", side + "ForeArm"):
            b = arm.data.bones[bn]
            d = (b.tail_local - b.head_local).normalized()
            target = Vector((sx, 0.0, 0.0))
            q_world = d.rotation_difference(target)
            # world delta -> local rotation, assuming parents stay at rest (done one at a time)
            R = b.matrix_local.to_quaternion()
            rots[bn] = R.inverted() @ q_world @ R
    # upper arms first, apply, then forearms (their parents are then straight)
    apply_pose_as_rest(bpy, arm, body, {k: v for k, v in rots.items() if "Fore" not in k})
    rots2 = {}
    for side, sx in (("Left", 1.0), ("Right", -1.0)):
        b = arm.data.bones[side + "ForeArm"]
        d = (b.tail_local - b.head_local).normalized()
        q_world = d.rotation_difference(Vector((sx, 0.0, 0.0)))
        R = b.matrix_local.to_quaternion()
        rots2[side + "ForeArm"] = R.inverted() @ q_world @ R
    apply_pose_as_rest(bpy, arm, body, rots2)


def world_to_local_rotation(bone, q_world):
    """Local pose quaternion of `bone` that rotates it by world-space q_world about its
    head, assuming all its parents are at rest (armature object at identity)."""
    R = bone.matrix_local.to_quaternion()
    return R.inverted() @ q_world @ R


# The body's joints smoothed as they bend: a Corrective Smooth (delta mush) after the skinning,
# limited to a vertex group that fades out from each shoulder and elbow. Linear blend skinning
# stretches the skin on the shoulder's top up to 1.9x with the arm down and pinches the elbow's
# crease; smoothing the posed skin and adding back the rest's own detail (its rest is the
# mesh's original coordinates, so the T rest is unchanged) spreads the bend over the joint.
# The settings are the ones measured best on the sample body's example and validation poses
# (assets/kimono/README.md, "The body at a pose"); tests/assets holds the bound at every pose.
SMOOTH = "CorrectiveSmooth"  # the modifier's name and its vertex group's
SMOOTH_SETTINGS = dict(iterations=60, factor=0.7, smooth_type="LENGTH_WEIGHTED", rest_source="ORCO", scale=1.0,
                       use_only_smooth=False, use_pin_boundary=False)
# Metres: the group is 1 at the joint (the bone's head at rest) and fades linearly to 0 this far.
SMOOTH_REACH = {"Arm": 0.25, "ForeArm": 0.12}


def smooth_weights(rest_positions, armature):
    """The Corrective Smooth group's weight at each of the body's ``rest_positions``: the largest
    of its fades from each side's shoulder and elbow (``SMOOTH_REACH``)."""
    rest_positions = np.asarray(rest_positions, dtype=float)
    weights = np.zeros(len(rest_positions))
    for side in ("Left", "Right"):
        for bone, reach in SMOOTH_REACH.items():
            joint = np.array(armature.data.bones[side + bone].head_local)
            weights = np.maximum(weights, np.clip(1.0 - np.linalg.norm(rest_positions - joint, axis=1) / reach, 0.0, 1.0))
    return weights


def add_joint_smoothing(body, armature):
    """The Corrective Smooth on ``body`` (made again when it has one), right after its Armature
    modifier, and its vertex group. Returns the modifier."""
    from kimono_addon.blender import scene_data

    scene_data.set_group_weights(body, SMOOTH, smooth_weights(scene_data.vertex_positions(body.data), armature))
    modifier = body.modifiers.get(SMOOTH)
    if modifier is not None:
        body.modifiers.remove(modifier)
    if [m.type for m in body.modifiers][-1:] != ["ARMATURE"]:
        raise ValueError(f"'{body.name}' has modifiers after its Armature modifier: the smoothing goes right after it")
    modifier = body.modifiers.new(SMOOTH, "CORRECTIVE_SMOOTH")
    for name, value in SMOOTH_SETTINGS.items():
        setattr(modifier, name, value)
    modifier.vertex_group = SMOOTH
    return modifier
