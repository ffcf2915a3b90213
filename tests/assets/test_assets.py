"""Checks of the shipped kimono sample assets (assets/kimono/).  No simulation here.

Run with the bpy venv:  python -m pytest -q tests/assets

Bounds (also documented in assets/kimono/README.md):
  * every target / validation OBJ has exactly the rest kimono's vertices and faces
    (same count, same face list = same order);
  * explosion: every edge below check.MAX_EDGE_STRETCH x its rest length (99.9 % of them
    below check.P999_EDGE_STRETCH x), and no garment
    vertex farther than MAX_BODY_DISTANCE from the posed body's surface;
  * penetration (body posed at the shape's own pose, distance to the nearest surface with
    mathutils.bvhtree, inside where a ray leaves the body more often than it enters): of the
    cloth the Pin group leaves free, at most check.MAX_INSIDE_FRACTION of the garment's vertices
    inside the body, none deeper than check.MAX_INSIDE_DEPTH (kimono_lab.assets.check, the
    bound the reach build refuses shapes by); the pinned obi and collar where the skinning
    puts them.
"""
import gzip
import json
import math
import os

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
from mathutils import Quaternion  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ASSETS = os.path.join(ROOT, "assets", "kimono")

MAX_BODY_DISTANCE = 0.45      # m, farthest garment vertex from the posed body surface
N_TARGETS = 18
MIN_VALIDATION = 8
ASSET_BUDGET_MB = 40
JOINT_BONES = {"ShoulderLeft": "LeftArm", "ShoulderRight": "RightArm",
               "ElbowLeft": "LeftForeArm", "ElbowRight": "RightForeArm"}


def read_obj(path):
    """(verts as written, i.e. Y up; faces as 0-based tuples) of a gzip'd OBJ."""
    v, f = [], []
    with gzip.open(path, "rt") as fh:
        for line in fh:
            if line.startswith("v "):
                v.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("f "):
                f.append(tuple(int(t.split("/")[0]) - 1 for t in line.split()[1:]))
    return np.array(v), f


def y_up_to_z_up(v):
    return np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)


def load_json(name):
    with open(os.path.join(ASSETS, name)) as fh:
        return json.load(fh)


def all_shapes():
    """Every shape shipped: the targets, the validation poses, and those of the validation poses
    from real capture and of the reach database already simulated (both built shape by shape)."""
    man = load_json("manifest.json")
    val = load_json("validation.json")
    out = [(t["name"], t["shape"], {b: d["quaternion"] for b, d in t.get("pose", {}).items()})
           for t in man["targets"]]
    out += [(p["name"], p["shape"], {b: d["quaternion"] for b, d in p["pose"].items()})
            for p in val["poses"]]
    for listing, folder in (("validation_real.json", ""), (os.path.join("reach", "manifest.json"), "reach")):
        if os.path.isfile(os.path.join(ASSETS, listing)):
            entries = load_json(listing)
            for p in entries.get("poses", entries.get("targets", [])):
                rel = os.path.join(folder, p["shape"])
                if os.path.isfile(os.path.join(ASSETS, rel)):
                    out.append((p["name"], rel, {b: d["quaternion"] for b, d in p["pose"].items()}))
    return out


@pytest.fixture(scope="module")
def rest():
    v, f = read_obj(os.path.join(ASSETS, "kimono_rest.obj.gz"))
    edges = set()
    for fc in f:
        for a in range(len(fc)):
            u, w = fc[a], fc[(a + 1) % len(fc)]
            edges.add((min(u, w), max(u, w)))
    e = np.array(sorted(edges))
    return dict(v=v, f=f, edges=e, len=np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1))


@pytest.fixture(scope="module")
def scene():
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ASSETS, "base.blend"))
    yield bpy.data
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture(scope="module")
def shapes(rest):
    return {name: (read_obj(os.path.join(ASSETS, rel)), pose) for name, rel, pose in all_shapes()}


# ---------------------------------------------------------------- manifest / files
def test_manifest_valid():
    man = load_json("manifest.json")
    assert man["format"] == 1 and man["obj_up"] == "Y"
    assert set(man["joints"]) == set(JOINT_BONES)
    for j, d in man["joints"].items():
        assert d["bone"] == JOINT_BONES[j] and d["region"] == j
        assert 0 < d["threshold"] < 1
    names = [t["name"] for t in man["targets"]]
    assert len(names) == N_TARGETS and len(set(names)) == len(names)
    for t in man["targets"]:
        assert t["joint"] in man["joints"]
        assert t["space"] == "posed"
        assert os.path.isfile(os.path.join(ASSETS, t["shape"])), t["shape"]
        q = np.array(t["rotation"]["quaternion"])
        assert q.shape == (4,) and abs(np.linalg.norm(q) - 1) < 1e-4
        bone = man["joints"][t["joint"]]["bone"]
        assert np.allclose(t["pose"][bone]["quaternion"], q)
        for b, d in t["pose"].items():
            assert abs(np.linalg.norm(d["quaternion"]) - 1) < 1e-4
            assert abs(abs(d["quaternion"][0]) - 1) > 1e-6, "rest bones are not listed"


def test_thresholds_make_neighbours_overlap():
    man = load_json("manifest.json")
    by_joint = {}
    for t in man["targets"]:
        by_joint.setdefault(t["joint"], []).append(Quaternion(t["rotation"]["quaternion"]))
    for j, qs in by_joint.items():
        qs = [Quaternion((1, 0, 0, 0))] + qs  # the rest pose is the first example
        angles = sorted(q.angle for q in qs)
        d = [((b - a) / 2) ** 2 for a, b in zip(angles, angles[1:])]
        thr = man["joints"][j]["threshold"]
        assert max(d) < thr < 3 * max(d), (j, d, thr)


def test_validation_poses_not_in_database():
    man = load_json("manifest.json")
    val = load_json("validation.json")
    assert len(val["poses"]) >= MIN_VALIDATION
    names = [p["name"] for p in val["poses"]]
    assert len(set(names)) == len(names)
    db = [{b: tuple(np.round(d["quaternion"], 4)) for b, d in t["pose"].items()}
          for t in man["targets"]]
    for p in val["poses"]:
        assert os.path.isfile(os.path.join(ASSETS, p["shape"]))
        pose = {b: tuple(np.round(d["quaternion"], 4)) for b, d in p["pose"].items()}
        assert pose and pose not in db
        for d in p["pose"].values():
            assert abs(np.linalg.norm(d["quaternion"]) - 1) < 1e-4


def test_asset_budget():
    total = 0
    for dp, _, fs in os.walk(os.path.join(ROOT, "assets")):
        total += sum(os.path.getsize(os.path.join(dp, f)) for f in fs)
    assert total < ASSET_BUDGET_MB * 1024 * 1024
    prev = os.path.join(ASSETS, "preview.png")
    if os.path.exists(prev):
        assert os.path.getsize(prev) < 500 * 1024


def test_body_files_and_licence():
    for f in ("base_body.obj.gz", "weights.cmu_mb.body.json.gz", "rig.cmu_mb.json",
              "t-pose.cmu_mb.json", "LICENSE.md"):
        assert os.path.isfile(os.path.join(ASSETS, "body", f)), f
    with open(os.path.join(ASSETS, "body", "LICENSE.md")) as fh:
        assert "CC0" in fh.read()


# ---------------------------------------------------------------- base scene
def test_base_blend(scene, rest):
    objs = scene.objects
    for n in ("Body", "Armature", "Kimono"):
        assert n in objs, n
    arm = objs["Armature"]
    for b in ("Hips", "Spine", "LeftArm", "LeftForeArm", "RightArm", "RightForeArm"):
        assert b in arm.data.bones
    # T rest: upper arms and forearms horizontal along +-X
    for b, sx in (("LeftArm", 1), ("LeftForeArm", 1), ("RightArm", -1), ("RightForeArm", -1)):
        bone = arm.data.bones[b]
        d = (bone.tail_local - bone.head_local).normalized()
        assert d.x * sx > 0.999, (b, d)
    k = objs["Kimono"]
    assert k.data.shape_keys is None
    assert [m.type for m in k.modifiers] == ["ARMATURE"] and k.modifiers[0].object == arm
    assert tuple(k.matrix_world.to_translation()) == (0, 0, 0)
    assert len(k.data.vertices) == len(rest["v"])
    assert len(k.data.polygons) == len(rest["f"])
    co = np.empty(len(k.data.vertices) * 3)
    k.data.vertices.foreach_get("co", co)
    # the exported rest OBJ keeps Blender's vertex order (Y up on disk)
    assert np.abs(co.reshape(-1, 3) - y_up_to_z_up(rest["v"])).max() < 1e-5
    faces = [tuple(p.vertices) for p in k.data.polygons]
    assert faces == rest["f"]


def test_base_vertex_groups(scene):
    k = scene.objects["Kimono"]
    names = {g.name for g in k.vertex_groups}
    regions = ("ShoulderLeft", "ShoulderRight", "ElbowLeft", "ElbowRight")
    assert set(regions) <= names
    idx = {k.vertex_groups[r].index: r for r in regions}
    tot = np.zeros(len(k.data.vertices))
    per = {r: np.zeros(len(k.data.vertices)) for r in regions}
    for v in k.data.vertices:
        for g in v.groups:
            if g.group in idx:
                assert 0.0 <= g.weight <= 1.0
                tot[v.index] += g.weight
                per[idx[g.group]][v.index] = g.weight
    assert tot.max() <= 1.0 + 1e-5
    co = np.array([v.co[:] for v in k.data.vertices])
    # sleeves belong to their side's regions, the centre of the body to none
    assert per["ShoulderLeft"][co[:, 0] > 0.45].mean() > 0.3
    assert per["ElbowLeft"][co[:, 0] > 0.55].mean() > 0.3
    assert per["ShoulderRight"][co[:, 0] < -0.45].mean() > 0.3
    # (the body's own weights give the scapulae a trace of the arm bones)
    assert per["ShoulderLeft"][co[:, 0] < 0].max() < 0.02
    assert per["ShoulderRight"][co[:, 0] > 0].max() < 0.02
    assert tot[np.abs(co[:, 0]) < 0.04].max() < 0.05
    # one connected mesh
    n = len(k.data.vertices)
    parent = np.arange(n)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a
    for e in k.data.edges:
        a, b = find(e.vertices[0]), find(e.vertices[1])
        if a != b:
            parent[a] = b
    assert len({find(i) for i in range(n)}) == 1


def test_a_thigh_stepping_forward_carries_the_skirt_in_front_of_it(scene):
    arm, k = scene.objects["Armature"], scene.objects["Kimono"]
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def posed():
        bpy.context.view_layer.update()
        mesh = k.evaluated_get(depsgraph).data
        return np.array([v.co[:] for v in mesh.vertices])

    rest = posed()
    thigh = arm.pose.bones["LeftUpLeg"]
    knee = arm.matrix_world @ thigh.tail
    # the skirt in front of each knee (the character faces -Y), at knee height
    side = np.sign(knee.x)
    near = (np.abs(rest[:, 2] - knee.z) < 0.05) & (rest[:, 1] < knee.y)
    left = near & (np.abs(rest[:, 0] - knee.x) < 0.04)
    right = near & (np.abs(rest[:, 0] + knee.x) < 0.04)
    assert left.sum() > 3 and right.sum() > 3 and side != 0
    mode, thigh.rotation_mode = thigh.rotation_mode, "QUATERNION"
    try:
        # 30 degrees forward about the world's left-right axis, through the hip
        turn = Quaternion((1.0, 0.0, 0.0), math.radians(-30.0))
        rest_frame = thigh.bone.matrix_local.to_quaternion()
        thigh.rotation_quaternion = rest_frame.inverted() @ turn @ rest_frame
        bpy.context.view_layer.update()
        stepped = arm.matrix_world @ thigh.tail
        moved = posed() - rest
    finally:
        thigh.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
        thigh.rotation_mode = mode
        bpy.context.view_layer.update()
    forward = knee.y - stepped.y
    assert forward > 0.1, "the knee did not go forward"
    # the panel in front of the stepping knee goes with it (on the hips alone: not at all), the
    # other stays
    share = -moved[left, 1] / forward
    assert 0.8 < np.median(share) < 1.2, np.median(share)
    assert np.abs(moved[right]).max() < 0.02
    assert np.linalg.norm(posed() - rest, axis=1).max() < 1e-6  # the pose put back


def test_the_eri_edge_runs_across_the_faces(scene):
    """The collar's colour comes from ``eri_side`` (build_assets.eri_edge): positive on the
    eri faces' vertices, and the Kimono and Eri materials both shade by it."""
    me = scene.objects["Kimono"].data
    side = np.empty(len(me.vertices))
    me.attributes["eri_side"].data.foreach_get("value", side)
    materials = [m.name for m in me.materials]
    inside = [np.count_nonzero(side[list(p.vertices)] > 0) for p in me.polygons]
    eri = [count for p, count in zip(me.polygons, inside) if materials[p.material_index] == "Eri"]
    assert eri and min(eri) >= 3  # an eri face has at most one corner outside the band
    assert any(0 < count < 4 for count in inside)  # faces the edge crosses
    for name in ("Kimono", "Eri"):
        nodes = me.materials[name].node_tree.nodes
        assert [n.attribute_name for n in nodes if n.type == "ATTRIBUTE"] == ["eri_side"], name


# ---------------------------------------------------------------- shapes
def test_topology_of_every_shape(rest, shapes):
    for name, ((v, f), _) in shapes.items():
        assert v.shape == rest["v"].shape, name
        assert f == rest["f"] or f == [], name  # the reach database's shapes are points only


def test_no_explosion_edge_stretch(rest, shapes):
    # The bound of kimono_lab.assets.check (MAX_EDGE_STRETCH, P999_EDGE_STRETCH), which the reach
    # build refuses shapes by, over the edges of the OBJ's faces.
    from kimono_lab.assets import check

    e = rest["edges"]
    for name, ((v, _), _) in shapes.items():
        worst, p999 = check.edge_stretch(rest["v"], v, e)
        assert worst < check.MAX_EDGE_STRETCH, (name, worst)
        assert p999 < check.P999_EDGE_STRETCH, (name, p999)


def _posed_body_bvh(scene, pose):
    arm = scene.objects["Armature"]
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
        pb.rotation_quaternion = pose.get(pb.name, (1, 0, 0, 0))
    bpy.context.view_layer.update()
    from kimono_lab import fidelity_motion

    # Its triangles, not its quads: a ray through a bent quad can miss the half it crossed.
    return fidelity_motion.body_surface(scene.objects["Body"], bpy.context.evaluated_depsgraph_get())


def body_metrics(bvh, verts_zup):
    """Farthest vertex from the body, fraction inside and deepest inside, by the analysis's
    inside test (``kimono_lab.fidelity_motion.signed_depths``: where the body winds around the
    vertex, not the side of the nearest triangle, which is wrong beside fingers and folds)."""
    from kimono_lab import fidelity_motion

    depth = fidelity_motion.signed_depths(bvh, np.asarray(verts_zup, dtype=float))
    inside = depth < 0
    return float(np.max(np.abs(depth))), float(np.mean(inside)), float(max(0.0, -depth.min()))


def test_shapes_stay_on_body_without_penetration(scene, rest, shapes):
    # The bound (kimono_lab.assets.check.garment_breaks, which the reach build refuses shapes
    # by) holds the cloth the Pin group leaves free; the pinned obi and collar must be where the
    # skinning puts them (an arm hanging by the waist passes through the obi's side: the pose's).
    from kimono_addon.blender import scene_data
    from kimono_lab.assets import check

    kimono, body, armature = scene.objects["Kimono"], scene.objects["Body"], scene.objects["Armature"]
    pinned = scene_data.group_weights(kimono, ["Pin"])[:, 0] >= 0.999
    items = [("Rest", (rest["v"], rest["f"]), {})] + [(n, vf, p) for n, (vf, p) in shapes.items()]
    for name, (v, _), pose in items:
        z_up = y_up_to_z_up(v)
        assert check.garment_breaks(kimono, body, armature, pose, z_up) == "", name
        far, _, _ = body_metrics(_posed_body_bvh(scene, pose), z_up)
        assert far < MAX_BODY_DISTANCE, (name, far)
        # The skinning alone at the pose _posed_body_bvh left the armature in.
        skinned = scene_data.vertex_positions(kimono.evaluated_get(bpy.context.evaluated_depsgraph_get()).data)
        assert np.abs(z_up[pinned] - skinned[pinned]).max() < 2e-3, name


def test_shapes_actually_follow_the_pose(rest, shapes):
    """Sanity: a lowered arm's sleeve is lower than at rest; the other sleeve barely moves."""
    r = y_up_to_z_up(rest["v"])
    lowered = {t["name"] for t in load_json("manifest.json")["targets"]}  # the T -> A database's
    for name, ((v, _), pose) in shapes.items():
        if not name.startswith("ShoulderLeft") or name not in lowered:
            continue
        s = y_up_to_z_up(v)
        left, right = r[:, 0] > 0.5, r[:, 0] < -0.5
        assert s[left, 2].mean() < r[left, 2].mean() - 0.02, name
        assert np.abs(s[right] - r[right]).max() < 0.1, name
