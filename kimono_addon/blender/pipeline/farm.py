"""Rendering on a farm: what a worker without the add-on would lose (``check``), a scene made
ready for such workers (``prepare``: the motion followed, the ratios baked or compiled into
drivers, the render set, every file packed and every path relative), and the frames joined
after (``assemble``: an MP4 and a contact sheet).

A farm worker opens the .blend with plain Blender: no add-on, and Python scripts in the file
not run (auto-run is off by default). So a garment driven by the add-on's Python handler keeps
the key values it was saved with, a driver with a Python expression does not evaluate, a file
that is not there or is named by an absolute path of this machine is missing, and a cloth
simulation that is not baked starts anew on every worker at its chunk's first frame.
"""
import math
import os
import sys
from dataclasses import dataclass

import bpy
import numpy as np

from ..drive import baking, native_backend
from . import render
from .errors import PipelineError, Progress
from .scene import check_writable, save_blend, written_whole

# The ID collections whose items can name a file on disk, and what to call them.
_FILE_DATA = (("images", "image"), ("libraries", "library"), ("sounds", "sound"), ("movieclips", "movie clip"),
              ("fonts", "font"), ("cache_files", "cache file"), ("volumes", "volume"))


@dataclass(frozen=True)
class Finding:
    kind: str  # "handler", "python driver", "script", "missing file", "absolute path", "simulation"
    message: str


def check():
    """What a worker without the add-on would render differently in the open file, one finding
    each (empty: farm-safe)."""
    found = []
    for obj in bpy.data.objects:
        settings = getattr(obj, "kimono", None)
        if obj.type == "MESH" and settings is not None and settings.enabled and settings.backend == "handler" \
                and len(settings.targets):
            found.append(Finding("handler", f"garment {obj.name!r} is driven by the add-on's Python frame handler: a "
                                            "worker renders its keys as saved; bake it or use the drivers backend"))
    for owner, driver in _drivers():
        if driver.type == "SCRIPTED" and not driver.is_simple_expression:
            found.append(Finding("python driver", f"{owner}: the driver {driver.expression[:60]!r} needs Python, which a "
                                                  "worker does not run"))
    for text in bpy.data.texts:
        if text.use_module:
            found.append(Finding("script", f"text {text.name!r} is registered to run when the file opens, which a worker "
                                           "does not do"))
    for collection, what in _FILE_DATA:
        for item in getattr(bpy.data, collection, ()):
            path = getattr(item, "filepath", "")
            if not path or getattr(item, "packed_file", None) is not None or _generated(item):
                continue
            if not path.startswith("//"):
                found.append(Finding("absolute path", f"{what} {item.name!r} is named by an absolute path ({path}), "
                                                      "not there on a worker; pack it or make the path relative"))
            if not os.path.exists(bpy.path.abspath(path, library=getattr(item, "library", None))):
                found.append(Finding("missing file", f"{what} {item.name!r}: {path} is missing"))
    for obj in bpy.data.objects:
        for modifier in obj.modifiers:
            cache = getattr(modifier, "point_cache", None)
            if modifier.type in {"CLOTH", "SOFT_BODY"} and modifier.show_render and cache is not None and not cache.is_baked:
                found.append(Finding("simulation", f"{obj.name!r}: {modifier.type.lower().replace('_', ' ')} "
                                                   f"{modifier.name!r} is not baked: every worker would simulate it anew "
                                                   "from its chunk's first frame"))
    return found


def _generated(image):
    return getattr(image, "source", "") in {"GENERATED", "VIEWER"}


def _drivers():
    """(owner name, driver) of every driver in the file."""
    for collection in ("objects", "meshes", "shape_keys", "materials", "node_groups", "worlds", "scenes", "armatures",
                       "lights", "cameras"):
        for item in getattr(bpy.data, collection, ()):
            data = getattr(item, "animation_data", None)
            if data is not None:
                for fcurve in data.drivers:
                    yield f"{item.name} {fcurve.data_path}", fcurve.driver
            tree = getattr(item, "node_tree", None)
            if tree is not None and tree.animation_data is not None:
                for fcurve in tree.animation_data.drivers:
                    yield f"{item.name} nodes {fcurve.data_path}", fcurve.driver


def report(findings, out=sys.stdout):
    """Print the findings, one a line; True when there are none."""
    for finding in findings:
        print(f"{finding.kind}: {finding.message}", file=out)
    if not findings:
        print("farm-safe: a worker without the add-on renders this file as it is", file=out)
    return not findings


def prepare(scene, garments, frames, out, drive="bake", engine="CYCLES", resolution=(640, 480), samples=16,
            overwrite=False):
    """Make the open scene render the same on a worker without the add-on and save it to ``out``:
    each garment baked over ``frames`` (``drive="bake"``) or on the drivers backend
    (``"drivers"``), the render set (engine, resolution, samples; a camera and a light where
    there are none), the frame range ``frames``, every external file packed and every path
    relative. Checked (``check``) before it is written: nothing is written when a finding
    remains. The path written."""
    if drive not in ("bake", "drivers"):
        raise PipelineError(f"--drive must be bake or drivers, got {drive!r}")
    check_writable(out, overwrite)
    start, end, step = frames
    for garment in garments:
        if drive == "bake":
            count = baking.bake(bpy.context, garment, start, end, step, progress=Progress(f"bake {garment.name}",
                                                                                        (end - start) // step + 1))
            print(f"baked {count} frames of {garment.name!r}", file=sys.stderr)
        else:
            try:
                garment.kimono.backend = "drivers"
                native_backend.compile_drivers(garment)
            except ValueError as error:
                raise PipelineError(f"{garment.name}: {error}") from None
            garment.kimono.enabled = True
    render.configure(scene, engine, resolution, samples)
    render.ensure_camera_and_light(scene, garments)
    scene.frame_start, scene.frame_end, scene.frame_step = start, end, step
    try:
        bpy.ops.file.pack_all()
    except RuntimeError as error:
        raise PipelineError(f"cannot pack the file's external data: {str(error).strip().splitlines()[-1]}") from None
    findings = [f for f in check() if f.kind != "absolute path"]  # packed: saved relative below
    if findings:
        raise PipelineError("the prepared scene would still render differently on a worker: "
                            + "; ".join(f.message for f in findings))
    save_blend(out)
    print(f"wrote {out}: farm-safe, frames {start}-{end}" + (f" every {step}" if step != 1 else ""))
    return out


def frame_files(folder, prefix="frame_"):
    """The PNG frames ``PREFIXNNNN.png`` in ``folder``, in frame order."""
    if not os.path.isdir(folder):
        raise PipelineError(f"{folder}: no such folder of frames")
    names = sorted(n for n in os.listdir(folder) if n.startswith(prefix) and n.endswith(".png")
                   and n[len(prefix):-4].lstrip("-").isdigit())
    names.sort(key=lambda n: int(n[len(prefix):-4]))
    if not names:
        raise PipelineError(f"{folder}: no frames {prefix}NNNN.png")
    return [os.path.join(folder, n) for n in names]


def assemble(folder, mp4=None, sheet=None, fps=24, prefix="frame_", overwrite=False, tiles=12, columns=4):
    """The frames of ``folder`` as an MP4 (Blender's sequencer and FFmpeg) and a contact sheet:
    ``tiles`` frames evenly spread, ``columns`` to a row, each labelled by its order. The paths."""
    if not (mp4 or sheet):
        raise PipelineError("give --mp4 and/or --sheet")
    if not (0 < fps <= 1000 and math.isfinite(fps)):
        raise PipelineError(f"--fps must be a positive number up to 1000, got {fps}")
    for path in (mp4, sheet):
        if path:
            check_writable(path, overwrite)
    paths = frame_files(folder, prefix)
    written = []
    if mp4:
        with written_whole(mp4) as temporary:
            render.encode_mp4(paths, temporary, int(round(fps)))
        written.append(mp4)
    if sheet:
        with written_whole(sheet) as temporary:
            contact_sheet(paths, temporary, tiles, columns)
        written.append(sheet)
    for path in written:
        print(f"wrote {path}")
    return written


def contact_sheet(paths, out, tiles=12, columns=4, width=320):
    """A PNG of ``tiles`` of the frames (evenly spread, first and last among them), each scaled to
    ``width`` pixels wide, ``columns`` to a row."""
    picked = [paths[int(round(i))] for i in np.linspace(0, len(paths) - 1, min(tiles, len(paths)))]
    images = [_pixels(p) for p in picked]
    height = max(1, int(round(width * images[0].shape[0] / images[0].shape[1])))
    rows = int(math.ceil(len(images) / columns))
    sheet = np.empty((rows * height, columns * width, 4), dtype=np.float32)
    sheet[...] = (0.05, 0.05, 0.06, 1.0)  # the empty tiles as a dark background
    for index, pixels in enumerate(images):
        row, column = divmod(index, columns)
        top = (rows - 1 - row) * height  # Blender's pixel rows run bottom up
        sheet[top:top + height, column * width:(column + 1) * width] = _resized(pixels, height, width)
    image = bpy.data.images.new("KimonoContactSheet", sheet.shape[1], sheet.shape[0], alpha=True)
    try:
        image.pixels.foreach_set(sheet.ravel())
        image.filepath_raw = out
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)


def _pixels(path):
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)


def _resized(pixels, height, width):
    """Nearest-pixel resize (a contact sheet's thumbnails need no more)."""
    rows = np.minimum((np.arange(height) * pixels.shape[0] / height).astype(int), pixels.shape[0] - 1)
    columns = np.minimum((np.arange(width) * pixels.shape[1] / width).astype(int), pixels.shape[1] - 1)
    return pixels[rows][:, columns]

