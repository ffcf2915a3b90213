"""Checks of the sample assets: the body's bound at a pose (``BodyBound``: does the body hold up
there, for cloth to be simulated against it), and renders of every target and validation shape
(front + side, Workbench) on the posed body, as contact sheets in out/asset_check/."""
import gzip
import json
import os

import numpy as np

from . import inside as insidelib
from . import render as R

# ---------------------------------------------------------------- the body's bound at a pose
# Cloth simulated against the body is only as clean as the body: where the skin of the shoulder
# stretches, the sleeve's shoulder stretches with it, and where an arm sinks into the torso the
# cloth caught between them is torn. A pose is one the body holds when
MAX_ARM_DEPTH = 0.002  # m: no vertex of an arm is deeper than this inside the rest of the body,
MAX_SHOULDER_STRETCH = 1.5  # no body edge near a shoulder is stretched past this against the T rest,
P999_SHOULDER_STRETCH = 1.4  # and 99.9% of them no further than this;
SHOULDER_REACH = 0.20  # m: "near": both ends this close to the shoulder joint (the upper arm's head) at rest.
ARM_WEIGHT = 0.5  # an arm's vertices: those its bones (the upper arm and all below it) weigh at least this
SIDES = ("Left", "Right")
REST_TOLERANCE = 1e-5  # m: the body at rest, evaluated, is its rest mesh within this
OFF_SKIN = 5e-4  # m: how far off its own skin an arm's vertex is asked whether another part is around it


class BodyBound:
    """The bound of ``body`` (skinned by ``armature``'s bones ``<side>Arm`` and below) at poses:
    what it needs of the body at rest, found once.

    An arm's vertex is inside the rest of the body when two winding numbers (exact, wherever the
    posed skin overlaps itself: ``inside.winding_numbers``) say so: the whole body's, a hair
    outside the vertex along its normal (it is inside some other part of the body: not the
    arm's own skin folding at the shoulder, which stays inside the arm), and that of the rest of
    the body (the body without the arm's faces, those with a vertex of the arm, closed where the
    arm was cut off by a fan from the middle of the cut's rim) at the vertex (the part it is in
    is not the arm itself: not the forearm folded onto the upper arm at a bent elbow). Its depth
    is the distance to the skin of the rest of the body."""

    def __init__(self, body, armature):
        from kimono_addon.blender import scene_data

        mesh = body.data
        self.body, self.armature = body, armature
        self.rest = scene_data.vertex_positions(mesh)
        self.edges = scene_data.edges(mesh)
        self.rest_lengths = np.linalg.norm(self.rest[self.edges[:, 0]] - self.rest[self.edges[:, 1]], axis=1)
        mesh.calc_loop_triangles()
        triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int64)
        mesh.loop_triangles.foreach_get("vertices", triangles)
        self.triangles = triangles = triangles.reshape(-1, 3)
        of_face = np.empty(len(mesh.loop_triangles), dtype=np.int64)
        mesh.loop_triangles.foreach_get("polygon_index", of_face)
        corners = np.empty(len(mesh.loops), dtype=np.int64)
        mesh.loops.foreach_get("vertex_index", corners)
        sizes = np.empty(len(mesh.polygons), dtype=np.int64)
        mesh.polygons.foreach_get("loop_total", sizes)
        face_of_corner = np.repeat(np.arange(len(sizes)), sizes)
        names = [g.name for g in body.vertex_groups]
        weights = scene_data.group_weights(body, names)
        self.sides = {}
        for side in SIDES:
            bone = armature.data.bones.get(side + "Arm")
            if bone is None:
                continue
            chain = {bone.name} | {b.name for b in bone.children_recursive}
            arm = weights[:, [k for k, n in enumerate(names) if n in chain]].sum(axis=1) >= ARM_WEIGHT
            on_arm = np.zeros(len(sizes), dtype=bool)
            np.logical_or.at(on_arm, face_of_corner, arm[corners])
            kept = triangles[~on_arm[of_face]]
            head = np.array(bone.head_local)
            near = np.all(np.linalg.norm(self.rest[self.edges] - head, axis=2) < SHOULDER_REACH, axis=1)
            self.sides[side] = dict(arm=np.flatnonzero(arm), near=np.flatnonzero(near), kept=kept,
                                    rims=_rims(kept))

    def closed_rest(self, side, positions):
        """The rest of the body for ``side``'s arm at ``positions``, closed: (vertices, triangles)."""
        part = self.sides[side]
        vertices, triangles = [positions], [part["kept"]]
        for rim in part["rims"]:  # a fan from the rim's middle, facing out as the body's faces do
            middle = len(positions) + len(vertices) - 1
            vertices.append(positions[np.unique(rim)].mean(axis=0)[None])
            triangles.append(np.stack([rim[:, 1], rim[:, 0], np.full(len(rim), middle)], axis=1))
        return np.vstack(vertices), np.vstack(triangles)

    def figures(self, positions, normals):
        """The bound's figures of the body at ``positions`` (its evaluated vertices, body space)
        with vertex ``normals``, per side: the worst and the 99.9th percentile stretch of the
        edges near the shoulder, how many of the arm's vertices are inside the rest of the body
        and the deepest (m)."""
        from mathutils import Vector
        from mathutils.bvhtree import BVHTree

        positions, normals = np.asarray(positions, dtype=float), np.asarray(normals, dtype=float)
        ratio = np.linalg.norm(positions[self.edges[:, 0]] - positions[self.edges[:, 1]], axis=1) / self.rest_lengths
        out = {}
        for side, part in self.sides.items():
            near = ratio[part["near"]]
            points = positions[part["arm"]]
            # The rest of the body first: it finds few, and the whole body is then asked only of those.
            found = np.flatnonzero(insidelib.winding_numbers(points, *self.closed_rest(side, positions)) > 0)
            if len(found):
                off_skin = points[found] + OFF_SKIN * normals[part["arm"][found]]
                found = found[insidelib.winding_numbers(off_skin, positions, self.triangles) > 0]
            deepest = 0.0
            if len(found):
                tree = BVHTree.FromPolygons(positions.tolist(), part["kept"].tolist(), all_triangles=True)
                deepest = max(tree.find_nearest(Vector(points[k]))[3] for k in found)
            out[side] = dict(stretch=float(near.max()), stretch_p999=float(np.percentile(near, 99.9)),
                             inside=int(len(found)), depth=float(deepest))
        return out

    def measure(self, pose):
        """``figures`` with the armature at ``pose`` ({bone: w x y z}, the others at rest), the body
        evaluated once; the armature is put back as it was."""
        import bpy

        from kimono_addon.blender import posing, scene_data

        with posing.rest_pose(self.armature) as bones:
            for name, rotation in pose.items():
                bones[name].rotation_quaternion = tuple(rotation)
            bpy.context.view_layer.update()
            evaluated = self.body.evaluated_get(bpy.context.evaluated_depsgraph_get())
            positions = scene_data.vertex_positions(evaluated.data)
            normals = np.empty(len(evaluated.data.vertices) * 3)
            evaluated.data.vertices.foreach_get("normal", normals)
        bpy.context.view_layer.update()
        return self.figures(positions, normals.reshape(-1, 3))


def _rims(triangles):
    """The rims of an open triangle mesh: per loop, its boundary edges as the faces run them."""
    half = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    size = int(half.max()) + 1
    code = half[:, 0] * size + half[:, 1]
    rim = half[~np.isin(half[:, 1] * size + half[:, 0], code)]
    if len(rim) == 0:
        return []
    # The loops: each vertex of a rim starts one edge; follow them round.
    starts = {int(a): int(b) for a, b in rim}
    loops, left = [], set(starts)
    while left:
        first = vertex = min(left)
        loop = []
        while vertex in left:
            left.discard(vertex)
            loop.append((vertex, starts[vertex]))
            vertex = starts[vertex]
        loops.append(np.array(loop, dtype=np.int64))
        if vertex != first:
            raise ValueError("the rest of the body's rim is not a loop: the arm is not cut off cleanly")
    return loops


# Picking poses to ship (the real validation poses), the bound less this much, so that they hold
# on every Blender version the tests run, whose skinning may differ in the last digits.
MARGIN = dict(depth=0.0005, stretch=0.01, stretch_p999=0.005)


def bound_breaks(figures, margin=None):
    """What of the bound ``figures`` (``BodyBound.figures``) break, as sentences ([] when none);
    with ``margin`` (like ``MARGIN``), the bound less that much."""
    margin = margin or {}
    depth = MAX_ARM_DEPTH - margin.get("depth", 0.0)
    stretch = MAX_SHOULDER_STRETCH - margin.get("stretch", 0.0)
    p999 = P999_SHOULDER_STRETCH - margin.get("stretch_p999", 0.0)
    out = []
    for side, f in figures.items():
        arm = f"the {side.lower()} arm"
        if f["depth"] > depth:
            out.append(f"{arm} is {f['depth'] * 1000:.1f} mm inside the body ({f['inside']} of its vertices inside; "
                       f"at most {depth * 1000:g} mm)")
        if f["stretch"] > stretch:
            out.append(f"the skin by {arm}'s shoulder stretches {f['stretch']:.3f}x (at most {stretch:g}x)")
        if f["stretch_p999"] > p999:
            out.append(f"the skin by {arm}'s shoulder stretches {f['stretch_p999']:.3f}x at its 99.9th percentile "
                       f"(at most {p999:g}x)")
    return out


# The garment's bound at a shape (tests/assets holds every shipped shape to it): no edge stretched
# to MAX_EDGE_STRETCH x its rest length, 99.9% of them below P999_EDGE_STRETCH x (the silk barely
# stretches: more is cloth caught where it cannot hang, not a drape).
MAX_EDGE_STRETCH = 1.6
P999_EDGE_STRETCH = 1.1


def edge_ratios(rest, shape, edges):
    """(E,) each edge's length at ``shape`` over its length at ``rest`` ((V, 3) positions each,
    ``edges`` (E, 2) vertex indices)."""
    return (np.linalg.norm(shape[edges[:, 0]] - shape[edges[:, 1]], axis=1)
            / np.maximum(np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1), 1e-9))


def edge_stretch(rest, shape, edges):
    """(worst, 99.9th percentile) of ``edge_ratios``."""
    ratio = edge_ratios(rest, shape, edges)
    return float(ratio.max()), float(np.percentile(ratio, 99.9))


# ... and of the cloth the Pin group leaves free (the pinned obi and collar follow the skinning,
# and an arm hanging within about 22 degrees of straight down passes through the obi's side,
# which stands 2-3 cm off the waist: the pose's, not the shape's), at most MAX_INSIDE_FRACTION of
# the garment's vertices inside the posed body and none deeper than MAX_INSIDE_DEPTH (m).
MAX_INSIDE_FRACTION = 0.001
MAX_INSIDE_DEPTH = 0.005


def garment_breaks(garment, body, armature, pose, shape):
    """What of the garment's bound ``shape`` ((V, 3) garment space, posed) breaks at ``pose``
    ({bone: w x y z}, the others at rest), as a sentence ("" when none): its edges' stretch over
    the garment's own mesh, and how deep its free cloth is inside the body posed so."""
    import bpy

    from kimono_addon.blender import posing, scene_data

    from .. import fidelity_motion

    mesh = garment.data
    out = [stretch_breaks(*edge_stretch(scene_data.vertex_positions(mesh), shape, scene_data.edges(mesh)))]
    free = scene_data.group_weights(garment, ["Pin"])[:, 0] == 0 if "Pin" in garment.vertex_groups else slice(None)
    with posing.rest_pose(armature) as bones:
        for name, rotation in pose.items():
            bones[name].rotation_quaternion = tuple(rotation)
        bpy.context.view_layer.update()
        tree = fidelity_motion.body_surface(body, bpy.context.evaluated_depsgraph_get())
    bpy.context.view_layer.update()
    depth = fidelity_motion.signed_depths(tree, np.asarray(shape, dtype=float)[free])
    inside = float(np.sum(depth < 0)) / len(shape)
    if inside >= MAX_INSIDE_FRACTION:
        out.append(f"{inside:.2%} of the vertices inside the body (the bound: below {MAX_INSIDE_FRACTION:.1%})")
    if -depth.min() >= MAX_INSIDE_DEPTH:
        out.append(f"cloth {-depth.min() * 1000:.1f} mm inside the body (the bound: below {MAX_INSIDE_DEPTH * 1000:.0f} mm)")
    return "; ".join(o for o in out if o)


def stretch_breaks(worst, p999):
    """What of the garment's bound a shape's ``edge_stretch`` breaks, as a sentence ("" when none)."""
    out = []
    if worst >= MAX_EDGE_STRETCH:
        out.append(f"an edge stretched {worst:.2f}x (the bound: below {MAX_EDGE_STRETCH}x)")
    if p999 >= P999_EDGE_STRETCH:
        out.append(f"99.9% of the edges below {p999:.3f}x (the bound: below {P999_EDGE_STRETCH}x)")
    return "; ".join(out)


def poses_the_body_breaks(body, armature, poses, bound=None):
    """Of ``poses`` ([(name, {bone: w x y z})]), those the body does not hold: [(name, what
    breaks, as one sentence)]. ``bound``: the body's ``BodyBound``, when made already."""
    bound = bound or BodyBound(body, armature)
    out = []
    for name, pose in poses:
        broken = bound_breaks(bound.measure(pose))
        if broken:
            out.append((name, "; ".join(broken)))
    return out


def read_obj_verts(path):
    """Vertices of a (gzip'd) OBJ, converted from Y up back to Blender's Z up."""
    op = gzip.open if path.endswith(".gz") else open
    v = []
    with op(path, "rt") as fh:
        for ln in fh:
            if ln.startswith("v "):
                v.append([float(t) for t in ln.split()[1:4]])
    v = np.array(v)
    return np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)


def _load_px(bpy, path):
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    px = np.array(img.pixels[:], dtype=np.float32).reshape(h, w, 4)
    bpy.data.images.remove(img)
    return px


def _save_px(bpy, px, path):
    h, w = px.shape[:2]
    img = bpy.data.images.new("sheet", w, h, alpha=True)
    img.pixels[:] = px.ravel()
    img.filepath_raw = path
    img.file_format = "PNG"
    img.save()
    bpy.data.images.remove(img)


def _label(px, text_idx):
    """Tiny index marker (no fonts needed): a row of dots = index in binary, top-left."""
    return px


def sheet(bpy, tiles, cols, path, scale=1):
    """tiles: list of (H,W,4) arrays (bottom-up rows, as Blender stores them)."""
    h, w = tiles[0].shape[:2]
    if scale > 1:
        tiles = [t[::scale, ::scale] for t in tiles]
        h, w = tiles[0].shape[:2]
    rows = (len(tiles) + cols - 1) // cols
    out = np.ones((rows * h, cols * w, 4), dtype=np.float32)
    for k, t in enumerate(tiles):
        r, c = divmod(k, cols)
        y0 = (rows - 1 - r) * h  # Blender images are bottom-up
        out[y0:y0 + h, c * w:(c + 1) * w] = t
    _save_px(bpy, out, path)
    return path


def render_all(bpy, asset_dir, out_dir, log, res=480):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(asset_dir, "manifest.json")) as fh:
        man = json.load(fh)
    with open(os.path.join(asset_dir, "validation.json")) as fh:
        val = json.load(fh)
    jobs = [("Rest", {}, "kimono_rest.obj.gz")]
    jobs += [(t["name"], t.get("pose", {}), t["shape"]) for t in man["targets"]]
    jobs += [(v["name"], v["pose"], v["shape"]) for v in val["poses"]]
    real_path = os.path.join(asset_dir, "validation_real.json")
    real = json.load(open(real_path))["poses"] if os.path.exists(real_path) else []
    jobs += [(v["name"], v["pose"], v["shape"]) for v in real]
    bpy.ops.wm.open_mainfile(filepath=os.path.join(asset_dir, "base.blend"))
    R.setup_render(bpy, res)
    arm = bpy.data.objects["Armature"]
    ob = bpy.data.objects["Kimono"]
    for m in list(ob.modifiers):
        ob.modifiers.remove(m)
    tiles = {}
    for name, pose, shape in jobs:
        p = os.path.join(asset_dir, shape)
        if not os.path.exists(p):
            continue
        co = read_obj_verts(p)
        ob.data.vertices.foreach_set("co", co.ravel())
        ob.data.update()
        for pb in arm.pose.bones:
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = pose.get(pb.name, {}).get("quaternion", (1, 0, 0, 0))
        bpy.context.view_layer.update()
        paths = R.render_views(bpy, os.path.join(out_dir, name), ("front", "side"))
        tiles[name] = [_load_px(bpy, q) for q in paths]
    log(f"rendered {len(tiles)} shapes x 2 views into {out_dir}")
    groups = {
        "targets": [n for n, _, _ in jobs if n == "Rest" or n in {t["name"] for t in man["targets"]}],
        "validation": [n for n, _, _ in jobs if n == "Rest" or n.startswith("V")],
        "real": [n for n, _, _ in jobs if n == "Rest" or n in {v["name"] for v in real}],
    }
    made = []
    for g, names in groups.items():
        names = [n for n in names if n in tiles]
        if not names:
            continue
        # each pose: front | side next to each other; 4 poses per row
        pair = []  # front | side (side cropped to its middle half)
        for n in names:
            fr, sd = tiles[n]
            w = sd.shape[1]
            pair.append(np.concatenate([fr, sd[:, w // 4: 3 * w // 4]], axis=1))
        made.append(sheet(bpy, pair, 5, os.path.join(out_dir, f"sheet_{g}.png"), scale=2))
        with open(os.path.join(out_dir, f"sheet_{g}.txt"), "w") as fh:
            fh.write("row-major, 5 per row, each front|side (cropped):\n" + "\n".join(names) + "\n")
    # small preview for the repository: front views of a few shapes
    pick = [n for n in PREVIEW if n in tiles]
    if pick:
        pv = os.path.join(out_dir, "preview.png")
        sheet(bpy, [tiles[n][0] for n in pick], 5, pv, scale=3)
        made.append(pv)
        with open(os.path.join(out_dir, "preview.txt"), "w") as fh:
            fh.write("row-major, 5 per row, front views:\n" + "\n".join(pick) + "\n")
    log("contact sheets: " + ", ".join(made))
    return made


PREVIEW = ["Rest", "ShoulderLeft_39", "ShoulderLeft_65", "ShoulderRight_52", "ElbowLeft_80",
           "ElbowRight_40", "V3_A45", "V4_A45_E30", "V6_L30E50_R50", "V9_A62_E45"]


def render_body_sheet(bpy, asset_dir, out_path, work_dir, log, res=360):
    """A contact sheet of the body alone (the kimono hidden) at the reach database's arm-down
    examples (the shoulder within 45 degrees of hanging down), both arms posed alike (the right
    one mirrored, as the database is), front and left side (Workbench), into ``out_path``."""
    from kimono_lab import contact_sheet

    from . import poses as poselib

    bpy.ops.wm.open_mainfile(filepath=os.path.join(asset_dir, "base.blend"))
    arm = bpy.data.objects["Armature"]
    bpy.data.objects["Kimono"].hide_render = True
    cam = R.setup_render(bpy, res)
    cam.data.ortho_scale = 1.15  # the torso and the arms, not the legs
    left, right = poselib.reach_shoulder(arm, "Left"), poselib.reach_shoulder(arm, "Right")
    low = [(q, mirrored) for q, mirrored in zip(left, right)
           if -poselib.arm_direction(arm, q).z >= np.cos(np.radians(45.0)) - 1e-6]
    os.makedirs(work_dir, exist_ok=True)
    tiles = {"front": [], "side": []}
    for index, (q, mirrored) in enumerate(low):
        d = poselib.arm_direction(arm, q)
        down = np.degrees(np.arccos(np.clip(-d.z, -1.0, 1.0)))
        azimuth = np.degrees(np.arctan2(-d.y, d.x))
        label = f"{int(round(down))} deg from down, az {int(round(azimuth)):+d}"  # az: from out (0) to forward (90)
        for pb in arm.pose.bones:
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = {"LeftArm": q, "RightArm": mirrored}.get(pb.name, (1, 0, 0, 0))
        bpy.context.view_layer.update()
        for view in ("front", "side"):
            cam.location = (R.VIEWS[view][0][0], R.VIEWS[view][0][1], 1.15)
            cam.rotation_euler = R.VIEWS[view][1]
            path = os.path.join(work_dir, f"{index:02d}_{label} ({view}).png")
            bpy.context.scene.render.filepath = path
            bpy.ops.render.render(write_still=True)
            tiles[view].append(path)
    half = (len(low) + 1) // 2
    rows = [(f"{view} {part + 1}", tiles[view][part * half:(part + 1) * half]) for part in range(2) for view in ("front", "side")]
    contact_sheet.contact_sheet([row for row in rows if row[1]], out_path, columns=half,
                                title="The sample body at the reach database's arm-down examples (Corrective Smooth on)")
    log(f"body sheet: {len(low)} poses into {out_path}")
    return out_path


def render_stretch_sheet(bpy, asset_dir, jobs, out_path, log, res=400, columns=4):
    """A contact sheet (``out_path``) of shapes on the posed body, each from the front and from
    the side of the left arm (the simulated one): edges past P999_EDGE_STRETCH x yellow, past MAX_EDGE_STRETCH x
    red, free cloth deeper than MAX_INSIDE_DEPTH inside the body magenta. ``jobs``: (name,
    {bone: w x y z}, shape path) of each, in order; returns their names."""
    import math

    from kimono_addon.blender import scene_data

    from .. import fidelity_motion

    bpy.ops.wm.open_mainfile(filepath=os.path.join(asset_dir, "base.blend"))
    R.setup_render(bpy, res)
    scene = bpy.context.scene
    scene.display.shading.color_type = "VERTEX"
    camera = scene.camera
    camera.data.ortho_scale = 1.2
    arm, ob = bpy.data.objects["Armature"], bpy.data.objects["Kimono"]
    mesh = ob.data
    rest, edges = scene_data.vertex_positions(mesh), scene_data.edges(mesh)
    free = scene_data.group_weights(ob, ["Pin"])[:, 0] == 0
    for m in list(ob.modifiers):
        ob.modifiers.remove(m)
    colours = mesh.color_attributes.new("stretch", "FLOAT_COLOR", "POINT")
    mesh.color_attributes.active_color = colours
    views = {"front": ((0.0, -3.0, 1.0), (math.radians(90), 0.0, 0.0)),
             "side": ((3.0, 0.0, 1.0), (math.radians(90), 0.0, math.radians(90)))}
    tiles, names = [], []
    work = os.path.join(os.path.dirname(os.path.abspath(out_path)), ".stretch_sheet")
    os.makedirs(work, exist_ok=True)
    for name, pose, shape in jobs:
        co = read_obj_verts(shape)
        ratio = edge_ratios(rest, co, edges)
        worst = np.zeros(len(co))
        np.maximum.at(worst, edges[:, 0], ratio)
        np.maximum.at(worst, edges[:, 1], ratio)
        colour = np.tile(np.array([0.25, 0.4, 0.75, 1.0], dtype=np.float32), (len(co), 1))
        colour[worst >= P999_EDGE_STRETCH] = (1.0, 0.8, 0.0, 1.0)
        colour[worst >= MAX_EDGE_STRETCH] = (1.0, 0.0, 0.0, 1.0)
        for pb in arm.pose.bones:
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = pose.get(pb.name, (1.0, 0.0, 0.0, 0.0))
        bpy.context.view_layer.update()
        tree = fidelity_motion.body_surface(bpy.data.objects["Body"], bpy.context.evaluated_depsgraph_get())
        deep = np.zeros(len(co), dtype=bool)
        deep[free] = fidelity_motion.signed_depths(tree, co[free]) <= -MAX_INSIDE_DEPTH
        colour[deep] = (1.0, 0.0, 1.0, 1.0)
        mesh.vertices.foreach_set("co", co.ravel())
        colours.data.foreach_set("color", colour.ravel())
        mesh.update()
        bpy.context.view_layer.update()
        pair = []
        for view, (location, rotation) in views.items():
            camera.location, camera.rotation_euler = location, rotation
            scene.render.filepath = os.path.join(work, f"{name}_{view}.png")
            bpy.ops.render.render(write_still=True)
            pair.append(_load_px(bpy, scene.render.filepath))
        gap = np.ones((res, res // 6, 4), dtype=np.float32)  # white between one shape's pair and the next's
        tiles.append(np.concatenate([pair[0], pair[1][:, res // 4: 3 * res // 4], gap], axis=1))
        names.append(name)
    sheet(bpy, tiles, max(1, min(columns, len(tiles))), out_path, scale=2)
    for leftover in os.listdir(work):
        os.remove(os.path.join(work, leftover))
    os.rmdir(work)
    log(f"stretch sheet: {len(names)} shapes into {out_path}")
    return names
