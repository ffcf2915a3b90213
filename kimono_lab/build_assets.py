"""Build the sample kimono assets (body, armature, kimono, 18 target shapes, validation
shapes, manifest, base.blend) deterministically with headless Blender (bpy wheel).

    python scripts/build_assets.py                    # everything, final quality
    python scripts/build_assets.py --quality draft    # fast iteration (fewer substeps)
    python scripts/build_assets.py --only-base        # body + kimono + rest settle only
    python scripts/build_assets.py --only ShoulderLeft_39 --only V3_A45
    python scripts/build_assets.py --render-only      # contact sheets of what is built
    python scripts/build_assets.py --refresh-base     # base.blend's collar edge and bone weights only
    python scripts/build_assets.py --fix-body         # base.blend's body smoothing only, the kimono untouched
    python scripts/build_assets.py --body-sheet       # docs/body_arms_down.png: the body at the arm-down examples
    python scripts/build_assets.py --real-validation [--pick-only]
                                                     # validation_real.json (and its shapes)
    python scripts/build_assets.py --from-anny-wheel anny-0.6.2-py3-none-any.whl
                                                     # re-derive assets/kimono/body/
"""
import argparse
import gzip
import json
import math
import os
import sys
import tempfile
import time

import bpy
import numpy as np

from kimono_addon.blender import posing, scene_data
from kimono_addon.blender.drive import pose_reading
from kimono_addon.blender.examples import cloth, export, part, simulate
from kimono_addon.blender.pipeline import build, motion, scene
from kimono_addon.blender.targets import mirroring
from kimono_addon.core import obj_io

from . import results
from .assets import body as bodylib
from .assets import kimono as kimonolib
from .assets import poses as poselib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

OUT = os.path.join(ROOT, "assets", "kimono")
BODY_DIR = os.path.join(OUT, "body")

SETTLE_FRAMES = 150     # rest-pose drape of the freshly cut kimono
MOVE_FRAMES = 24        # rest -> pose
MOVE_FRAMES_LARGE = 36  # rest -> pose when a bone turns more than LARGE_ANGLE (slower
LARGE_ANGLE = 70.0      # forearm: the sleeve otherwise snags on the swinging hand)
HOLD_FRAMES = 48        # hold the pose while the cloth settles
FPS = 24

T0 = time.time()


def log(msg):
    print(f"[{time.time() - T0:7.1f}s] {msg}", flush=True)


def gz_write(path, data: bytes):
    """``data`` gzip'd (no time stamp) at ``path``, written under a temporary name and renamed:
    a build stopped half-way leaves no half shape, which a rerun would take as made."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path + ".tmp", "wb") as fh:
        with gzip.GzipFile(fileobj=fh, mode="wb", mtime=0, filename="") as gz:
            gz.write(data)
    os.replace(path + ".tmp", path)


def reset_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    sc = bpy.context.scene
    sc.render.fps = FPS
    sc.frame_start = 1
    sc.frame_end = 1
    sc.unit_settings.system = "METRIC"
    sc.unit_settings.scale_length = 1.0


def material(name, rgba):
    m = bpy.data.materials.new(name)
    m.diffuse_color = rgba
    return m


KIMONO_RGBA, ERI_RGBA = (0.13, 0.22, 0.50, 1), (0.92, 0.90, 0.84, 1)


def eri_edge(me, km):
    """The eri's colour edge, straight: its faces (material Eri) and the Kimono's both shade
    by the per-vertex attribute ``eri_side`` (metres inside the band), white above 0. Faces
    are in the band or not, so by the material alone its slanted inner edge is a staircase
    of the lattice's cells; the attribute, interpolated across each face, is not. The
    viewport colours (Workbench) stay per material."""
    attribute = me.attributes.get("eri_side") or me.attributes.new("eri_side", "FLOAT", "POINT")
    attribute.data.foreach_set("value", km.eri_side.astype(np.float32))
    for name in ("Kimono", "Eri"):
        m = me.materials[name]
        m.use_nodes = True
        nodes, link = m.node_tree.nodes, m.node_tree.links.new
        nodes.clear()
        side = nodes.new("ShaderNodeAttribute")
        side.attribute_name = "eri_side"
        inside = nodes.new("ShaderNodeMath")
        inside.operation = "GREATER_THAN"
        inside.inputs[1].default_value = 0.0
        link(side.outputs["Fac"], inside.inputs[0])
        colour = nodes.new("ShaderNodeMix")
        colour.data_type = "RGBA"
        link(inside.outputs[0], colour.inputs[0])  # Factor
        colour.inputs[6].default_value, colour.inputs[7].default_value = KIMONO_RGBA, ERI_RGBA  # A, B (colour)
        # A diffuse BSDF: what Cycles renders a material without nodes with.
        shader = nodes.new("ShaderNodeBsdfDiffuse")
        link(colour.outputs[2], shader.inputs["Color"])
        link(shader.outputs[0], nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])


REGIONS = ("ShoulderLeft", "ShoulderRight", "ElbowLeft", "ElbowRight")


def set_skin_weights(ob, km, body, arm):
    """The kimono's bone vertex groups from the body's weights (``kimonolib.skin_weights``),
    made anew; returns the joints' region weights they give."""
    bones = [b.name for b in arm.data.bones]
    W = kimonolib.skin_weights(km, body, bones, scene_data.group_weights(body, bones))
    for j, b in enumerate(bones):
        if np.any(W[:, j] > 0):
            scene_data.set_group_weights(ob, b, W[:, j])
        elif b in ob.vertex_groups:
            ob.vertex_groups.remove(ob.vertex_groups[b])
    return kimonolib.region_weights(km, bones, W)


def refresh_base():
    """What base.blend derives from the kimono's cut without simulating, made again on the
    existing file, its geometry untouched: the eri's colour edge (``eri_edge``) and the bone
    weights (``set_skin_weights``).  The kimono is cut again (deterministic); its faces'
    materials and the joints' regions must agree with the file's, since the targets were
    simulated with them, before anything is saved."""
    path = os.path.join(OUT, "base.blend")
    bpy.ops.wm.open_mainfile(filepath=path)
    ob, arm = bpy.data.objects["Kimono"], bpy.data.objects["Armature"]
    km = kimonolib.build_kimono(bpy.data.objects["Body"], arm)
    index = np.empty(len(ob.data.polygons), dtype=np.int64)
    ob.data.polygons.foreach_get("material_index", index)
    if len(km.verts) != len(ob.data.vertices) or not np.array_equal(index, km.face_mat):
        sys.exit("the kimono cut again does not match base.blend: rebuild the assets instead")
    before = scene_data.group_weights(ob, list(REGIONS))
    regions = set_skin_weights(ob, km, bpy.data.objects["Body"], arm)
    after = np.stack([np.where(regions[g] > 1e-4, regions[g], 0.0) for g in REGIONS], axis=1)
    if not np.allclose(before, after, atol=1e-6):
        sys.exit("the joints' regions came out other than base.blend's: rebuild the assets instead")
    eri_edge(ob.data, km)
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True)
    log("base.blend: eri edge and bone weights refreshed")


def refuse_broken(poses):
    """Stop the build (status 2), one line on stderr per pose of ``poses`` ([(name, {bone:
    w x y z})]) that the body of the open scene does not hold (``check.BodyBound``: the arm
    inside the body, the shoulder's skin overstretched), naming the pose and the figure: cloth
    simulated there would be torn by the body, not shaped by the pose."""
    from .assets import check

    broken = check.poses_the_body_breaks(bpy.data.objects["Body"], bpy.data.objects["Armature"], poses)
    for name, why in broken:
        print(f"build_assets: the body does not hold pose {name}: {why}", file=sys.stderr)
    if broken:
        sys.exit(2)


def fingerprint(objects):
    """A digest of what the build must leave exactly as it is in ``objects`` (meshes and
    armatures): vertices, faces, edges, vertex groups and their weights, attributes, materials,
    shape keys, modifiers, transforms, bones."""
    import hashlib

    digest = hashlib.sha256()

    def add(*parts):
        for piece in parts:
            digest.update(piece.tobytes() if isinstance(piece, np.ndarray) else repr(piece).encode())

    for ob in objects:
        add(ob.name, ob.type, [tuple(r) for r in ob.matrix_world], ob.parent.name if ob.parent else None)
        if ob.type == "ARMATURE":
            add([(b.name, tuple(b.head_local), tuple(b.tail_local), [tuple(r) for r in b.matrix_local],
                  b.parent.name if b.parent else None) for b in ob.data.bones])
            continue
        me = ob.data
        for collection, field, kind, width in ((me.vertices, "co", np.float32, 3), (me.edges, "vertices", np.int32, 2),
                                               (me.polygons, "loop_total", np.int32, 1),
                                               (me.polygons, "material_index", np.int32, 1),
                                               (me.loops, "vertex_index", np.int32, 1)):
            values = np.empty(len(collection) * width, dtype=kind)
            collection.foreach_get(field, values)
            add(values)
        names = [g.name for g in ob.vertex_groups]
        add(names, scene_data.group_weights(ob, names).astype(np.float32))
        for attribute in sorted(me.attributes, key=lambda a: a.name):
            if attribute.name.startswith(".") or not len(attribute.data):
                continue
            field = next(f for f in ("vector", "color", "value") if hasattr(attribute.data[0], f))
            first = getattr(attribute.data[0], field)
            values = [0] * (len(attribute.data) * (len(first) if hasattr(first, "__len__") else 1))
            attribute.data.foreach_get(field, values)
            add(attribute.name, attribute.domain, attribute.data_type, values)
        add([(m.name, tuple(m.diffuse_color), sorted(n.bl_idname for n in m.node_tree.nodes) if m.node_tree else None)
             for m in me.materials], me.shape_keys is not None,
            [(m.name, m.type, getattr(getattr(m, "object", None), "name", None)) for m in ob.modifiers])
    return digest.hexdigest()


def fix_body():
    """The body's joint smoothing (``bodylib.add_joint_smoothing``) put on the existing base.blend
    and nothing else: the target shapes were simulated on this file's kimono, so its geometry,
    its weights and the rest of the garment must stay exactly as they are (checked on the file
    written, before it replaces base.blend), and so must the body's rest (the T rest of the
    smoothed body is checked to be the rest mesh)."""
    from .assets import check

    path = os.path.join(OUT, "base.blend")
    bpy.ops.wm.open_mainfile(filepath=path)
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    kept = [bpy.data.objects[n] for n in ("Kimono", "Armature")]
    before = fingerprint(kept)
    body, arm = bpy.data.objects["Body"], bpy.data.objects["Armature"]
    rest = scene_data.vertex_positions(body.data)
    bodylib.add_joint_smoothing(body, arm)
    with posing.rest_pose(arm):
        bpy.context.view_layer.update()
        at_rest = scene_data.vertex_positions(body.evaluated_get(bpy.context.evaluated_depsgraph_get()).data)
    moved = float(np.abs(at_rest - rest).max())
    if moved > check.REST_TOLERANCE:
        sys.exit(f"build_assets: the smoothed body moves {moved * 1000:.3f} mm at rest: not saved")
    temporary = os.path.join(OUT, "base.fixing.blend")
    bpy.ops.wm.save_as_mainfile(filepath=temporary, compress=True, copy=True)
    bpy.ops.wm.open_mainfile(filepath=temporary)
    after = fingerprint([bpy.data.objects[n] for n in ("Kimono", "Armature")])
    if after != before:
        os.remove(temporary)
        sys.exit("build_assets: the kimono or the armature changed in the file written: base.blend left as it was")
    os.replace(temporary, path)
    log(f"base.blend: the body's joint smoothing added (at rest within {moved * 1000:.4f} mm); the kimono unchanged")


def build_base(quality):
    reset_scene()
    data = bodylib.BodyData(BODY_DIR)
    arm, body = bodylib.build_body_and_armature(bpy, data)
    bodylib.add_joint_smoothing(body, arm)
    body.data.materials.append(material("Skin", (0.80, 0.62, 0.52, 1.0)))
    log(f"body: {len(body.data.vertices)} verts, {len(body.data.polygons)} faces; "
        f"armature: {len(arm.data.bones)} bones (T rest)")

    km = kimonolib.build_kimono(body, arm)
    log(f"kimono cut: {km.info['n_verts']} verts, {km.info['n_faces']} faces")
    me = bpy.data.meshes.new("Kimono")
    me.from_pydata(km.verts.tolist(), [], [list(f) for f in km.faces])
    me.update()
    for nm, c in (("Kimono", KIMONO_RGBA), ("Obi", (0.78, 0.58, 0.18, 1)), ("Eri", ERI_RGBA)):
        me.materials.append(material(nm, c))
    me.polygons.foreach_set("material_index", km.face_mat.tolist())
    eri_edge(me, km)
    for p in me.polygons:
        p.use_smooth = True
    ob = bpy.data.objects.new("Kimono", me)
    bpy.context.scene.collection.objects.link(ob)

    regions = set_skin_weights(ob, km, body, arm)
    for g in REGIONS:
        vg = ob.vertex_groups.new(name=g)
        for i in np.nonzero(regions[g] > 1e-4)[0]:
            vg.add([int(i)], float(regions[g][i]), "REPLACE")
    vg = ob.vertex_groups.new(name="Pin")
    for i in np.nonzero(km.pin > 0)[0]:
        vg.add([int(i)], float(km.pin[i]), "REPLACE")
    mod = ob.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    log("kimono skinned: bone groups + ShoulderLeft/Right, ElbowLeft/Right regions + Pin")

    # Drape at rest: the add-on's own settling (Simulate Examples' cloth) with no pose to reach,
    # held a fixed SETTLE_FRAMES: every example starts from this drape, so it is settled further
    # than the residual test would (150 frames left 0.08 mm a frame at p95).
    scene.ensure_registered()
    log(f"rest drape: {SETTLE_FRAMES} frames ({quality})")
    t = time.time()
    steps = []
    co = simulate.run(simulate.settling(ob, arm, {}, body, ["Pin"], quality, "rest drape", hold=SETTLE_FRAMES,
                                        stop_early=False), lambda frame, frames: steps.append(frame))
    log(f"rest drape: {len(steps)} frames in {time.time() - t:.0f} s")
    bpy.context.scene.frame_set(1)
    ob.data.vertices.foreach_set("co", co.ravel())
    ob.data.update()
    bpy.context.scene.frame_end = MOVE_FRAMES + HOLD_FRAMES
    path = os.path.join(OUT, "base.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True)
    log(f"saved {os.path.relpath(path, ROOT)}")
    export_obj(ob, os.path.join(OUT, "kimono_rest.obj.gz"))
    return dict(settle_frames=len(steps), n_verts=len(me.vertices),
                n_faces=len(me.polygons), info={k: (round(v, 5) if isinstance(v, float) else v)
                                                for k, v in km.info.items()})


def export_obj(ob, gz_path):
    """Blender's OBJ exporter (default axes: Y up, -Z forward), gzip'd."""
    for o in bpy.context.scene.objects:
        o.select_set(o == ob)
    bpy.context.view_layer.objects.active = ob
    with tempfile.TemporaryDirectory() as td:
        p = os.path.join(td, "shape.obj")
        bpy.ops.wm.obj_export(filepath=p, export_selected_objects=True, apply_modifiers=True,
                              export_eval_mode="DAG_EVAL_VIEWPORT", export_uv=False,
                              export_normals=False, export_materials=False,
                              export_triangulated_mesh=False, export_vertex_groups=False,
                              forward_axis="NEGATIVE_Z", up_axis="Y")
        with open(p, "rb") as fh:
            data = fh.read()
    gz_write(gz_path, data)


def simulate_pose(name, pose, quality, rel_path, faces=True, region=None, bounded=False, close=False):
    """Open base.blend, simulate the kimono from its rest drape into ``pose`` ({bone: wxyz})
    with the add-on's own Simulate Examples (``simulate.settling``: its cloth, its settling
    test) pinned by the ``Pin`` group, and write the settled, posed shape to ``rel_path``
    (Y up like Blender's OBJ exporter, 0.1 mm: what a cloth simulation can promise, and it
    compresses to about half of micrometres).

    ``region``: the vertex group of the joint the shape is an example of. As Simulate Examples
    does by default, the cloth is then that region and ``part.MARGIN`` around it, the rest of the
    garment skinned, and the region's settling ends the run; None: the whole garment (a
    validation pose, which moves several joints and is the truth the examples are measured by).

    ``close``: the body's close contact (``cloth.CLOSE_CONTACT``), as the reach database's arms
    hanging by the torso need. Returns (frames, seconds, what of the garment's bound the shape
    breaks: "" when none). With ``bounded``, a shape that breaks it (``check.garment_breaks``) is
    written under ``refused/`` beside its folder instead, for a look and a decision."""
    from .assets import check

    scene.ensure_registered()
    bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
    refuse_broken([(name, pose)])
    arm, body, ob = bpy.data.objects["Armature"], bpy.data.objects["Body"], bpy.data.objects["Kimono"]
    inside = keep = None
    if region is not None:
        inside = scene_data.group_weights(ob, [region])[:, 0] > 0
        keep = part.keep_mask(ob, inside)
    t = time.time()
    steps = []
    posed = simulate.run(simulate.settling(ob, arm, {b: tuple(q) for b, q in pose.items()}, body, ["Pin"], quality, name,
                                           region=inside, keep=keep, close=close),
                         lambda frame, frames: steps.append(frames))
    seconds = round(time.time() - t, 1)
    broken = check.garment_breaks(ob, body, arm, pose, posed)
    if bounded and broken:
        log(f"  {name:22s} {len(steps)} frames in {seconds:5.1f} s: refused, {broken}")
        rel_path = refused_path(rel_path)
    sizes, corners = scene_data.face_topology(ob.data)
    y_up = np.stack([posed[:, 0], posed[:, 2], -posed[:, 1]], axis=1)
    if not faces:  # points only: the importer then checks the vertex count alone
        sizes = corners = None
    gz_write(os.path.join(OUT, rel_path), obj_io.format_obj(y_up, sizes, corners, decimals=4))
    log(f"  {name:22s} {len(steps)} frames in {seconds:5.1f} s" + (f" ({broken})" if broken else ""))
    return len(steps), seconds, broken


def refuse_made(path, name, pose, report, section, refused):
    """Hold a shape made already at ``path`` (if there) to the garment's bound as it is now: one
    that breaks it (a run before may have kept it) is moved to ``refused_path`` and listed in
    ``refused`` ({name: figures}) with what it broke, its figures taken from ``report[section]``."""
    from .assets import check

    if not os.path.exists(path):
        return
    objects = bpy.data.objects
    broken = check.garment_breaks(objects["Kimono"], objects["Body"], objects["Armature"], pose, check.read_obj_verts(path))
    if broken:
        log(f"  {name:22s} made before: refused, {broken}")
        moved = refused_path(path)
        os.makedirs(os.path.dirname(moved), exist_ok=True)
        os.replace(path, moved)
        refused[name] = dict(report.get(section, {}).pop(name, {}), broken=broken)


def refused_path(path):
    """Where a shape the bound refuses is kept: ``refused/`` beside its folder."""
    folder, name = os.path.split(path)
    return os.path.join(os.path.dirname(folder), "refused", name)


def record(report, section, refused, name, figures, broken):
    """A shape's simulation in the build report: its ``figures`` under ``report[section]``, or,
    when it broke the bound, under ``refused`` with what it ``broke``."""
    if broken:
        refused[name] = dict(figures, broken=broken)
        report.get(section, {}).pop(name, None)
    else:
        refused.pop(name, None)
        report.setdefault(section, {})[name] = figures


def real_rotations():
    """Per frame, the local rotations of the four arm bones of base.blend's armature following
    the sample clip, as ``evaluate`` reads them: (frame numbers, {bone: (N, 4)})."""
    scene.ensure_registered()
    bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
    garment, arm = bpy.data.objects["Kimono"], bpy.data.objects["Armature"]
    garment.kimono.armature = arm
    motion.retarget_bvh(os.path.join(ROOT, "assets", "mocap", poselib.REAL_CLIP), 0.056, [garment])
    sc = bpy.context.scene
    frames = list(range(sc.frame_start, sc.frame_end + 1))
    rotations = {b: [] for b in poselib.REAL_BONES}
    for frame in frames:
        sc.frame_set(frame)
        evaluated = arm.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for b in rotations:
            rotations[b].append(pose_reading.local_rotation(evaluated, b))
    return frames, {b: np.array(v) for b, v in rotations.items()}


def build_real_validation(quality, redo=False, pick_only=False):
    """validation_real.json and its shapes: ``poselib.real_validation`` of the sample clip, of the
    poses the body holds (``check.BodyBound``, with ``check.MARGIN`` to spare), each simulated unless its file is there already
    (so a long build resumes where it stopped); with ``pick_only``, the poses only."""
    from .assets import check

    frames, rotations = real_rotations()
    bound = check.BodyBound(bpy.data.objects["Body"], bpy.data.objects["Armature"])
    refused = []

    def holds(pose):
        broken = check.bound_breaks(bound.measure(pose), check.MARGIN)
        if broken:
            refused.append(broken)
        return not broken

    poses = poselib.real_validation(rotations, frames, holds=holds)
    log(f"real validation: {len(poses)} poses picked; {len(refused)} frames passed over that the body does not hold")
    document = poselib.validation_json(poses)
    document["note"] = (f"Poses of real capture ({poselib.REAL_CLIP}, frames picked by kimono_lab.assets.poses."
                        "spread_frames among those the body holds) that are NOT in manifest.json; bones not listed "
                        "are at rest. Quaternions: pose_bone.rotation_quaternion (w x y z).")
    results.write_json(os.path.join(OUT, "validation_real.json"), document)
    if pick_only:
        return
    report_path = os.path.join(OUT, "build_report.json")
    report = json.load(open(report_path)) if os.path.exists(report_path) else {}
    refused = report.setdefault("real_validation_refused", {})
    if not redo:  # the scene as saved, not the clip's retarget the picking left on the armature
        bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
        for pose in poses:
            refuse_made(os.path.join(OUT, pose["shape"]), pose["name"], pose["pose"], report, "real_validation", refused)
        write_report(report_path, report)
    for pose in poses:
        if not redo and (os.path.exists(os.path.join(OUT, pose["shape"])) or pose["name"] in refused):
            log(f"  {pose['name']}: made already" + (" (refused)" if pose["name"] in refused else ""))
            continue
        frames_used, seconds, broken = simulate_pose(pose["name"], pose["pose"], quality, pose["shape"], close=True,
                                                     bounded=True)
        record(report, "real_validation", refused, pose["name"], dict(quality=quality, frames=frames_used, seconds=seconds),
               broken)
        write_report(report_path, report)


REACH = os.path.join(OUT, "reach")
REACH_FULL = os.path.join(ROOT, "out", "reach")


def reach_order(plan, arm):
    """The order the reach database is simulated in, so that a build stopped half-way has the
    poses that matter most: the shoulder within 45 degrees of hanging down (the plan's first
    rings), then the elbow, then the rest of the shoulder."""
    shoulder = [t for t in plan if t["joint"].startswith("Shoulder")]
    low = [t for t in shoulder if -poselib.arm_direction(arm, t["rotation"]).z >= math.cos(math.radians(45.0)) - 1e-6]
    return low + [t for t in plan if t["joint"].startswith("Elbow")] + [t for t in shoulder if t not in low]


def reach_manifest(plan, made):
    """Format 1 manifest of the reach examples made so far (``made``: names)."""
    joints = {}
    for joint, bone in (("ShoulderLeft", "LeftArm"), ("ElbowLeft", "LeftForeArm")):
        joints[joint] = {"bone": bone, "threshold": poselib.REACH_THRESHOLDS[joint.removesuffix("Left")],
                         "region": joint, "distance": "swing_twist", "twist_weight": poselib.REACH_TWIST_WEIGHT}
    return {"format": 1, "obj_up": "Y", "joints": joints,
            "targets": [{"name": t["name"], "joint": t["joint"], "rotation": {"quaternion": t["rotation"]},
                         "shape": t["shape"], "space": "posed",
                         "pose": {b: {"quaternion": q} for b, q in t["pose"].items()}}
                        for t in plan if t["name"] in made]}


def write_reach_manifest(plan):
    """reach/manifest.json: the planned examples whose shape is made and kept."""
    results.write_json(os.path.join(REACH, "manifest.json"),
                       reach_manifest(plan, {t["name"] for t in plan if os.path.exists(os.path.join(REACH, t["shape"]))}))


def build_reach(quality, redo=False, limit=None):
    """The left side of the reach database into assets/kimono/reach/: each planned example
    simulated unless its shape is there already, at most ``limit`` of them this run (a build of
    hours spans several runs), the manifest rewritten after each. A shape that breaks the
    garment's bound (``check.stretch_breaks``: the cloth caught where it cannot hang) is not
    kept: the build report lists it under ``refused`` with what it broke, and a later run passes
    it over unless ``redo``."""
    os.makedirs(os.path.join(REACH, "targets"), exist_ok=True)
    bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
    arm = bpy.data.objects["Armature"]
    plan = reach_order(poselib.reach_database(arm), arm)
    refuse_broken([(t["name"], t["pose"]) for t in plan])
    report_path = os.path.join(REACH, "build_report.json")
    report = json.load(open(report_path)) if os.path.exists(report_path) else {}
    refused = report.setdefault("refused", {})
    for target in plan:
        if not redo:
            refuse_made(os.path.join(REACH, target["shape"]), target["name"], target["pose"], report, "shapes", refused)
    planned = {t["name"] for t in plan}
    for name in [n for n in report.get("shapes", {}) if n not in planned]:  # left the plan: not the database's
        report["shapes"].pop(name)
        log(f"  {name:22s} no longer planned: left out of the manifest")
    write_report(report_path, report)
    write_reach_manifest(plan)
    done = 0
    for number, target in enumerate(plan, 1):
        path = os.path.join(REACH, target["shape"])
        if not redo and (os.path.exists(path) or target["name"] in refused):
            continue
        if limit is not None and done >= limit:
            break
        log(f"reach {number}/{len(plan)}: {target['name']}")
        frames, seconds, broken = simulate_pose(target["name"], target["pose"], quality, os.path.relpath(path, OUT),
                                                faces=False, region=target["joint"], bounded=True, close=True)
        record(report, "shapes", refused, target["name"], dict(quality=quality, frames=frames, seconds=seconds), broken)
        # With --redo, the other place's shape of an earlier run is no longer this one.
        stale = path if broken else refused_path(path)
        if os.path.exists(stale):
            os.remove(stale)
        write_report(report_path, report)
        done += 1
        write_reach_manifest(plan)
    missing = [t["name"] for t in plan if not os.path.exists(os.path.join(REACH, t["shape"]))
               and t["name"] not in refused]
    log(f"reach: {len(plan) - len(missing) - len(refused)} of {len(plan)} examples made, {len(refused)} refused"
        + (f"; next: {missing[0]}" if missing else ""))


def render_refused():
    """docs/reach_refused.png: every refused shape kept (the reach database's, then the real
    validation's), with the figures that refused it in docs/reach_refused.txt."""
    from .assets import check

    bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
    plan = {t["name"]: t for t in poselib.reach_database(bpy.data.objects["Armature"])}
    real = {p["name"]: p for p in json.load(open(os.path.join(OUT, "validation_real.json")))["poses"]}
    jobs, lines = [], []
    for listing, folder, poses, section in ((os.path.join(REACH, "build_report.json"), os.path.join(REACH, "refused"), plan,
                                             "refused"),
                                            (os.path.join(OUT, "build_report.json"), os.path.join(OUT, "refused"), real,
                                             "real_validation_refused")):
        refused = json.load(open(listing)).get(section, {}) if os.path.exists(listing) else {}
        for name, figures in sorted(refused.items()):
            path = os.path.join(folder, f"{name}.obj.gz")
            if name in poses and os.path.exists(path):
                pose = poses[name]["pose"]
                jobs.append((name, {b: tuple(q["quaternion"] if isinstance(q, dict) else q) for b, q in pose.items()}, path))
                lines.append(f"{name}: {figures['broken']}")
    out = os.path.join(ROOT, "docs", "reach_refused.png")
    names = check.render_stretch_sheet(bpy, OUT, jobs, out, log)
    write_text(os.path.join(ROOT, "docs", "reach_refused.txt"),
               "row-major, 4 per row, each front | left side; yellow: edges past "
               f"{check.P999_EDGE_STRETCH}x, red: past {check.MAX_EDGE_STRETCH}x, magenta: free cloth more than "
               f"{check.MAX_INSIDE_DEPTH * 1000:.0f} mm inside the body\n" + "\n".join(lines) + "\n")
    return names


def write_text(path, text):
    with open(path + ".tmp", "w") as fh:
        fh.write(text)
    os.replace(path + ".tmp", path)


def finish_reach(tolerance=0.05):
    """The reach database whole, into out/reach/ (made again from the committed left side in a
    minute, so not committed itself): the left side's examples built
    into a scene, mirrored onto the right with the add-on's Mirror (the draped kimono is
    symmetric only to within ``tolerance``, its fronts overlapping, so the correctives are
    mirrored, not the shapes), and written by its Export Database, points only, 0.1 mm."""
    with tempfile.TemporaryDirectory() as directory:
        blend = os.path.join(directory, "reach.blend")
        garment = build.build("Kimono", os.path.join(REACH, "manifest.json"), os.path.join(OUT, "base.blend"), blend)
        made = mirroring.mirror_targets(garment, "Left", tolerance)
        log(f"reach: mirrored {len(made)} examples onto the right")
        path = export.export_database(garment, REACH_FULL, "posed", overwrite=True, decimals=4,
                                      faces=False)
    log(f"reach: wrote {os.path.relpath(path, ROOT)} ({len(garment.kimono.targets)} examples)")


def q_list(q):
    return [round(float(c), 6) for c in q]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quality", choices=sorted(cloth.QUALITY), default="final")
    ap.add_argument("--only-base", action="store_true")
    ap.add_argument("--skip-base", action="store_true", help="reuse the existing base.blend")
    ap.add_argument("--only", action="append", default=[], help="simulate only these shapes")
    ap.add_argument("--render-only", action="store_true")
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--from-anny-wheel", help="re-derive assets/kimono/body from the anny wheel")
    ap.add_argument("--refresh-base", action="store_true",
                    help="only make the eri's colour edge and the bone weights again in the existing "
                         "base.blend (see refresh_base)")
    ap.add_argument("--fix-body", action="store_true",
                    help="only add the body's joint smoothing to the existing base.blend, the kimono left exactly "
                         "as it is (see fix_body)")
    ap.add_argument("--body-sheet", action="store_true",
                    help="only the contact sheet of the body at the reach database's arm-down examples "
                         "(docs/body_arms_down.png)")
    ap.add_argument("--pick-only", action="store_true",
                    help="with --real-validation: write validation_real.json's poses, simulate none")
    ap.add_argument("--real-validation", action="store_true",
                    help="only the validation poses from real capture (validation_real.json): pick them "
                         "from the sample clip and simulate those whose shape is missing (resumable)")
    ap.add_argument("--refused-sheet", action="store_true",
                    help="only docs/reach_refused.png: the shapes the garment's bound refused (reach/refused/, "
                         "refused/), front and left side, their overstretched edges coloured")
    ap.add_argument("--reach", action="store_true",
                    help="only the reach database's left side (assets/kimono/reach/): simulate the examples "
                         "whose shape is missing (resumable)")
    ap.add_argument("--limit", type=int, help="with --reach: at most this many examples this run")
    ap.add_argument("--reach-finish", action="store_true",
                    help="the reach database with both sides (out/reach/): the left side mirrored")
    ap.add_argument("--redo", action="store_true", help="with --real-validation or --reach: simulate every pose again")
    a = ap.parse_args()
    if a.refresh_base:
        refresh_base()
        return
    if a.fix_body:
        fix_body()
        return
    if a.body_sheet:
        from .assets import check
        with tempfile.TemporaryDirectory() as work:
            check.render_body_sheet(bpy, OUT, os.path.join(ROOT, "docs", "body_arms_down.png"), work, log)
        return
    if a.real_validation:
        build_real_validation(a.quality, a.redo, a.pick_only)
        return
    if a.refused_sheet:
        render_refused()
        return
    if a.reach:
        build_reach(a.quality, a.redo, a.limit)
        return
    if a.reach_finish:
        finish_reach()
        return

    if a.from_anny_wheel:
        bodylib.derive_from_wheel(a.from_anny_wheel, BODY_DIR)
        log("body files derived from the anny wheel")
    os.makedirs(os.path.join(OUT, "targets"), exist_ok=True)
    os.makedirs(os.path.join(OUT, "validation"), exist_ok=True)
    report_path = os.path.join(OUT, "build_report.json")
    report = {}
    if os.path.exists(report_path):
        with open(report_path) as fh:
            report = json.load(fh)
    report["quality"] = a.quality
    report["frames"] = dict(settle=SETTLE_FRAMES, move=MOVE_FRAMES, hold=HOLD_FRAMES, fps=FPS,
                            move_large=MOVE_FRAMES_LARGE, large_angle_deg=LARGE_ANGLE)

    if not a.render_only:
        if not a.skip_base and not a.only:
            report["base"] = build_base(a.quality)
        if a.only_base:
            write_report(report_path, report)
            return
        # bone rest frames, for world -> local rotations
        bpy.ops.wm.open_mainfile(filepath=os.path.join(OUT, "base.blend"))
        arm = bpy.data.objects["Armature"]
        targets = poselib.database(arm)
        valid = poselib.validation(arm)
        manifest = poselib.manifest(targets)
        with open(os.path.join(OUT, "manifest.json"), "w") as fh:
            json.dump(manifest, fh, indent=1)
            fh.write("\n")
        vj = poselib.validation_json(valid)
        with open(os.path.join(OUT, "validation.json"), "w") as fh:
            json.dump(vj, fh, indent=1)
            fh.write("\n")
        jobs = [(t["name"], t["pose"], t["shape"]) for t in targets] + \
               [(v["name"], v["pose"], v["shape"]) for v in valid]
        refuse_broken([(name, pose) for name, pose, _ in jobs if not a.only or name in a.only])
        log(f"simulating {len(jobs)} shapes ({a.quality}, {MOVE_FRAMES}+{HOLD_FRAMES} frames)")
        for name, pose, shape in jobs:
            if a.only and name not in a.only:
                continue
            frames, seconds, _ = simulate_pose(name, pose, a.quality, shape)
            report.setdefault("frames_used", {})[name] = frames
            report.setdefault("seconds", {})[name] = seconds
            write_report(report_path, report)
        if not a.only and not a.skip_base:
            report["build_seconds_without_renders"] = round(time.time() - T0, 1)
        write_report(report_path, report)
    if not a.no_render:
        from .assets import check
        check.render_all(bpy, OUT, os.path.join(ROOT, "out", "asset_check"), log)
    log("done")


def write_report(path, report):
    results.write_json(path, report, sort_keys=True)


if __name__ == "__main__":
    main()
