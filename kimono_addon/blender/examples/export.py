"""Export Database: a garment's examples as a delivery the importer reads back: ``manifest.json``
(format 1) and one ``.obj.gz`` per example, in rest space or posed as the garment hangs at the
example's pose. Written to a temporary folder beside the destination and moved into place
whole, so an interrupted export leaves no half-written delivery. Over an earlier delivery
(``overwrite``), only the delivery's own files are replaced: the manifest, the files it names in
``targets/`` and ``regions/``; whatever else the folder holds stays."""
import gzip
import json
import os
import re
import shutil
import tempfile

import numpy as np

from ...core import manifest as manifest_io
from ...core import obj_io, paths, skinning
from .. import garment as garment_model
from .. import scene_data
from . import capture


def _file_name(name, taken, folder="targets", suffix=".obj.gz"):
    """A file name for ``name`` safe on every file system, distinct (case-insensitively) from ``taken``."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "example"
    candidate, n = stem, 1
    while candidate.lower() in taken:
        n += 1
        candidate = f"{stem}_{n}"
    taken.add(candidate.lower())
    return f"{folder}/{candidate}{suffix}"


def export_database(garment, folder, space="posed", overwrite=False, decimals=6, faces=True):
    """Write ``garment``'s joints and examples to ``folder``; the manifest's path. ``decimals``:
    of the coordinates, in the garment's units (6: a micrometre in metres; 4, a tenth of a
    millimetre, what a cloth simulation can promise, compresses to about half). ``faces``: off
    writes points-only OBJs (the importer then checks the vertex count alone), half the size."""
    if not (isinstance(decimals, int) and 1 <= decimals <= 9):
        raise capture.ExampleFailure(f"decimals must be a whole number from 1 to 9, got {decimals!r}")
    if space not in ("posed", "rest"):
        raise capture.ExampleFailure(f"space must be 'posed' or 'rest', got {space!r}")
    joints, targets = garment_model.joints_of(garment), garment_model.targets_of(garment)
    key = garment.data.shape_keys
    if not targets or key is None:
        raise capture.ExampleFailure(f"garment {garment.name!r} has no examples to export")
    missing = [t.name for t in targets if t.name not in key.key_blocks]
    if missing:
        raise capture.ExampleFailure(f"shape keys missing for targets: {', '.join(missing)}")
    folder = _check_folder(folder, overwrite)
    modifier = scene_data.armature_modifier(garment)
    at_pose = garment_model.skinning_matrices(garment, modifier) if (space == "posed" and modifier is not None) else None
    sizes, corners = scene_data.face_topology(garment.data) if faces else (None, None)
    joint_bones = {j.name: j.bone for j in joints}
    manifest = {"format": manifest_io.FORMAT_VERSION, "obj_up": "Z", "obj_scale": 1.0,
                "mode": garment_model.setting(garment, "mode"), "fallback": garment_model.setting(garment, "fallback"),
                "joints": {}, "targets": []}
    staging = tempfile.mkdtemp(prefix=f".{os.path.basename(folder)}.", dir=os.path.dirname(folder))
    try:
        os.makedirs(os.path.join(staging, "targets"))
        os.makedirs(os.path.join(staging, "regions"))
        regions, region_files = {}, set()
        for joint in joints:
            entry = manifest["joints"][joint.name] = {"bone": joint.bone, "threshold": joint.threshold, "power": joint.power,
                                                      "distance": joint.distance, "twist_weight": joint.twist_weight}
            if joint.region and joint.region in garment.vertex_groups:
                # The region travels with the delivery: its weights, one per vertex.
                relative = regions.get(joint.region)
                if relative is None:
                    relative = regions[joint.region] = _file_name(joint.region, region_files, "regions", ".txt.gz")
                    weights = scene_data.group_weights(garment, [joint.region])[:, 0]
                    with gzip.open(os.path.join(staging, relative), "wb", compresslevel=6) as handle:
                        np.savetxt(handle, weights, fmt="%.6g")
                entry["region"], entry["region_weights"] = joint.region, relative
        taken = set()
        for target in targets:
            positions = scene_data.key_positions(key.key_blocks[target.name])
            target_space = "rest"
            if at_pose is not None:
                positions = skinning.skin(positions, at_pose({joint_bones[target.joint]: tuple(target.rotation)}))
                target_space = "posed"
            relative = _file_name(target.name, taken)
            with gzip.open(os.path.join(staging, relative), "wb", compresslevel=6) as handle:
                handle.write(obj_io.format_obj(positions, sizes, corners, decimals))
            manifest["targets"].append({"name": target.name, "joint": target.joint,
                                        "rotation": {"quaternion": [float(v) for v in np.round(tuple(target.rotation), 9)]},
                                        "shape": relative, "space": target_space})
        with open(os.path.join(staging, "manifest.json"), "w") as handle:
            json.dump(manifest, handle, indent=1)
            handle.write("\n")
        _put_in_place(staging, folder)
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # the staging folder is ours alone
    return os.path.join(folder, "manifest.json")


DELIVERY_FOLDERS = ("targets", "regions")


def _check_folder(folder, overwrite):
    """The delivery's folder as an absolute path, checked before any work: a new folder in an
    existing one, an empty folder, or (with ``overwrite``) a folder whose delivery files may be
    replaced. No link where a file would be written, no name too long."""
    problem = paths.output_problem(folder, "folder")
    if problem:
        raise capture.ExampleFailure(problem)
    folder = os.path.abspath(folder)
    parent = os.path.dirname(folder)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise capture.ExampleFailure(f"{parent}: not a folder that can be written (make it first)")
    if not os.path.exists(folder):
        return folder
    if not os.path.isdir(folder):
        raise capture.ExampleFailure(f"{folder} exists and is not a folder")
    if os.listdir(folder) and not overwrite:
        raise capture.ExampleFailure(f"{folder} exists and is not an empty folder: pass overwrite to replace "
                                     "the delivery's files in it (nothing else in it is touched)")
    for name in (*DELIVERY_FOLDERS, "manifest.json"):
        inside = os.path.join(folder, name)
        if os.path.islink(inside):
            raise capture.ExampleFailure(f"{inside} is a symbolic link: the delivery is not written through links")
        if name in DELIVERY_FOLDERS and os.path.exists(inside) and not os.path.isdir(inside):
            raise capture.ExampleFailure(f"{inside} exists and is not a folder")
    return folder


def _previous_delivery(folder):
    """The files an earlier manifest.json in ``folder`` named in the delivery's own folders
    (targets/, regions/): the old delivery, which a new one replaces. Anything else, or a
    manifest that cannot be read, names nothing."""
    try:
        with open(os.path.join(folder, "manifest.json"), encoding="utf-8") as handle:
            old = json.load(handle)
    except (OSError, ValueError, RecursionError):
        return set()
    named = set()
    if not isinstance(old, dict):
        return named
    entries = [t.get("shape") for t in old.get("targets", []) if isinstance(t, dict)] if isinstance(
        old.get("targets"), list) else []
    if isinstance(old.get("joints"), dict):
        entries += [j.get("region_weights") for j in old["joints"].values() if isinstance(j, dict)]
    for relative in entries:
        if not isinstance(relative, str):
            continue
        head, _, name = relative.partition("/")
        if head in DELIVERY_FOLDERS and name and "/" not in name and "\\" not in name and name not in (".", ".."):
            named.add(f"{head}/{name}")
    return named


def _put_in_place(staging, folder):
    """Move the staged delivery into ``folder``: the whole staging folder when ``folder`` is new;
    else file by file, the manifest last, and then the old delivery's files that the new one does
    not write are removed. Nothing else in ``folder`` is touched."""
    mode = 0o777 & ~_umask()
    if not os.path.exists(folder):
        os.chmod(staging, mode)  # mkdtemp's 0700 is for staging only
        for name in DELIVERY_FOLDERS:
            os.chmod(os.path.join(staging, name), mode)
        os.replace(staging, folder)
        return
    old = _previous_delivery(folder)
    written = set()
    for name in DELIVERY_FOLDERS:
        os.makedirs(os.path.join(folder, name), mode=mode, exist_ok=True)
        for file_name in sorted(os.listdir(os.path.join(staging, name))):
            relative = f"{name}/{file_name}"
            os.replace(os.path.join(staging, relative), os.path.join(folder, relative))
            written.add(relative)
    os.replace(os.path.join(staging, "manifest.json"), os.path.join(folder, "manifest.json"))
    for relative in sorted(old - written):
        path = os.path.join(folder, relative)
        if os.path.isfile(path) and not os.path.islink(path):
            os.remove(path)


def _umask():
    current = os.umask(0)
    os.umask(current)
    return current
