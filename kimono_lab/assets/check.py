"""Render every target and validation shape (front + side, Workbench) on the posed body
and assemble contact sheets in out/asset_check/."""
import gzip
import json
import os

import numpy as np

from . import render as R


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
