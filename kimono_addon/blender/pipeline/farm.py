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
import re
import sys
from contextlib import ExitStack
from dataclasses import dataclass

import bpy
import numpy as np

from ...core import limits
from ...core.png_header import PngError, read_header, read_whole
from .. import garment as garment_model
from ..drive import baking, native_backend
from . import render
from .errors import PipelineError, Progress
from .scene import check_writable, frame_range, save_blend, written_whole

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
        if garment_model.is_driven(obj):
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


def report(findings, out=None):
    """Print the findings, one a line (to ``out``, by default the ``sys.stdout`` of the moment:
    the CLI may have replaced it since this module was imported); True when there are none."""
    out = out or sys.stdout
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
    check_settings(resolution, samples, frames)
    check_writable(out, overwrite)
    start, end, step = frames
    for garment in garments:
        if drive == "bake":
            count = baking.bake(bpy.context, garment, start, end, step, progress=Progress(f"bake {garment.name}",
                                                                                        (end - start) // step + 1))
            print(f"baked {count} frames of {garment.name!r}", file=sys.stderr)
        else:
            try:
                garment_model.configure(garment, backend="drivers")
                native_backend.compile_drivers(garment)
            except ValueError as error:
                raise PipelineError(f"{garment.name}: {error}") from None
            garment_model.configure(garment, enabled=True)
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


def check_settings(resolution, samples, frames=None):
    """farm-prepare's resolution, samples and frame range within the limits (docs/farm.md,
    "Limits"), so that a typo is refused before a scene is opened, not saved at a size no worker
    can render: one ``PipelineError`` naming every value out of range. ``frames``: the --frames
    text or (start, end, step); None for the scene's own range (always within Blender's)."""
    problems = []
    (width, height), (least, most) = resolution, limits.RESOLUTION_RANGE
    if not (least <= width <= most and least <= height <= most):
        problems.append(f"--resolution {width}x{height}: each side must be {least} to {most:,} pixels")
    least, most = limits.SAMPLES_RANGE
    if not least <= samples <= most:
        problems.append(f"--samples {samples}: must be {least} to {most:,}")
    if frames:
        start, end, _ = frame_range(frames, None) if isinstance(frames, str) else frames
        least, most = limits.FARM_FRAME_RANGE
        if start < least or end > most:
            problems.append(f"--frames {start}:{end}: frame numbers must be {least} to {most:,} (a Blender scene's range)")
    if problems:
        raise PipelineError("; ".join(problems))


_FRAME_NUMBER = re.compile(r"-?[0-9]{1,9}")  # at most 9 digits: past any frame number, within int()'s reach
_NAMED = 3  # files a refusal names before "and N more", to keep it one readable line


def _named(items):
    items = list(items)
    more = f" and {len(items) - _NAMED} more" if len(items) > _NAMED else ""
    return ", ".join(items[:_NAMED]) + more


def frame_files(folder, prefix="frame_"):
    """The PNG frames ``PREFIXNNNN.png`` in ``folder``, in frame order, and the step between their
    numbers. Refused, in one line naming the files, when a file whose name begins with ``prefix``
    is not such a frame (``frame_2a.png``, ``frame_0001.jpg``), when two files are one frame
    (``frame_2.png`` and ``frame_0002.png``) or padded unlike the rest, or when the numbers leave
    a gap (a lone ``frame_0999.png`` far past the rest): each would put a wrong or missing frame
    in the film without a word."""
    if not os.path.isdir(folder):
        raise PipelineError(f"{folder}: no such folder of frames")
    found, strays, twins = {}, [], []
    for name in sorted(os.listdir(folder)):
        if not name.startswith(prefix):
            continue
        digits = name[len(prefix):-len(".png")] if name.endswith(".png") else ""
        if not _FRAME_NUMBER.fullmatch(digits) or not os.path.isfile(os.path.join(folder, name)):
            strays.append(name)
        elif int(digits) in found:
            twins.append(f"{found[int(digits)]} and {name}")
        else:
            found[int(digits)] = name
    if strays:
        raise PipelineError(f"{folder}: not frames named {prefix}NNNN.png, beside the frames: {_named(strays)}; "
                            "move them away")
    if twins:
        raise PipelineError(f"{folder}: two files for one frame: {_named(twins)}")
    if not found:
        raise PipelineError(f"{folder}: no frames {prefix}NNNN.png")
    numbers = sorted(found)
    # Blender pads every number to one width (frame_#### gives 0001 ... 9999, then 10000): the
    # width that names most of the frames is taken as the folder's.
    widths = {len(name) - len(prefix) - len(".png") for name in found.values()}
    padded = min(([found[n] for n in numbers if found[n] != f"{prefix}{n:0{width}d}.png"] for width in widths), key=len)
    if padded:
        raise PipelineError(f"{folder}: frames numbered unlike the rest, padded to other widths: {_named(padded)}")
    steps = np.diff(numbers)
    step = int(steps.min()) if len(steps) else 1
    gaps = [f"{a + step}" + (f"-{b - step}" if b - a > 2 * step else "") + f" (between {found[a]} and {found[b]})"
            for a, b in zip(numbers, numbers[1:]) if b - a != step]
    if gaps:
        every = f" (every {step})" if step != 1 else ""
        raise PipelineError(f"{folder}: frames missing{every}: {_named(gaps)}")
    return [os.path.join(folder, found[n]) for n in numbers], step


def check_frames(paths, even=False):
    """The frames' one size (width, height), checked before any frame is loaded: first from their
    PNG headers alone (within the limit a side, all one size, even sides with ``even``: an H.264
    MP4 needs them), then each read whole (``core.png_header.read_whole``: not cut short by a
    worker that stopped, not damaged, which would crash Blender's sequencer). Refused in one
    line naming the frames."""
    folder = os.path.dirname(paths[0])
    sizes, broken = {}, []
    for path in paths:
        size, why = _read(path, read_header)
        if why:
            broken.append(f"{os.path.basename(path)} ({why})")
        else:
            sizes.setdefault(size, []).append(os.path.basename(path))
    _refuse_broken(folder, broken)
    most = limits.RESOLUTION_RANGE[1]
    large = [f"{names[0]} is {w}x{h}" for (w, h), names in sizes.items() if w > most or h > most]
    if large:
        raise PipelineError(f"{folder}: frames larger than {most:,} pixels a side: {_named(large)}")
    if len(sizes) > 1:
        ranked = sorted(sizes.items(), key=lambda item: -len(item[1]))
        (w, h), _ = ranked[0]
        others = [f"{names[0]} is {ow}x{oh}" + (f" (and {len(names) - 1} more)" if len(names) > 1 else "")
                  for (ow, oh), names in ranked[1:]]
        raise PipelineError(f"{folder}: the frames are not all one size: most are {w}x{h}, but {_named(others)}")
    (width, height), = sizes
    if even and (width % 2 or height % 2):
        raise PipelineError(f"{folder}: the frames are {width}x{height}: an H.264 MP4 needs even sides (render at an "
                            "even resolution, or make only --sheet)")
    broken = [f"{os.path.basename(path)} ({why})" for path in paths for _, why in [_read(path, read_whole)] if why]
    _refuse_broken(folder, broken)
    return width, height


def _read(path, read):
    """((width, height), None) by ``read``, or (None, why) when the file is no whole PNG."""
    try:
        header = read(path)
    except PngError as error:
        return None, str(error)
    except OSError as error:
        return None, f"cannot be read: {error.strerror}"
    return (header.width, header.height), None


def _refuse_broken(folder, broken):
    if broken:
        raise PipelineError(f"{folder}: frames that are not whole PNGs: {_named(broken)}")


def _same_file(a, b):
    a, b = os.path.realpath(a), os.path.realpath(b)
    return a == b or (os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b))


def assemble(folder, mp4=None, sheet=None, fps=24, prefix="frame_", overwrite=False, tiles=12, columns=4):
    """The frames of ``folder`` as an MP4 (Blender's sequencer and FFmpeg) and a contact sheet:
    ``tiles`` frames evenly spread, ``columns`` to a row. Every frame
    is checked first (``frame_files``, ``check_frames``); both outputs are written under temporary
    names and renamed only once both are whole. The paths."""
    if not (mp4 or sheet):
        raise PipelineError("give --mp4 and/or --sheet")
    if not (0 < fps <= 1000 and math.isfinite(fps)):
        raise PipelineError(f"--fps must be a positive number up to 1000, got {fps}")
    outputs = [path for path in (mp4, sheet) if path]
    if mp4 and sheet and _same_file(mp4, sheet):
        raise PipelineError(f"--mp4 and --sheet name one file ({mp4}): give each its own")
    for path in outputs:
        check_writable(path, overwrite)
    paths, step = frame_files(folder, prefix)
    for path in outputs:
        if any(_same_file(path, frame) for frame in paths):
            raise PipelineError(f"{path} is one of the frames: write the MP4 and the sheet elsewhere")
    check_frames(paths, even=bool(mp4))
    if step != 1:
        print(f"note: the frames are numbered {step} apart ({len(paths)} of them)", file=sys.stderr)
    with ExitStack() as whole:  # each renamed into place as the stack closes, only when no step failed
        if mp4:
            render.encode_mp4(paths, whole.enter_context(written_whole(mp4)), int(round(fps)))
        if sheet:
            contact_sheet(paths, whole.enter_context(written_whole(sheet)), tiles, columns)
    for path in outputs:
        print(f"wrote {path}")
    return outputs


def contact_sheet(paths, out, tiles=12, columns=4, width=320):
    """A PNG of ``tiles`` of the frames (evenly spread, first and last among them), each scaled to
    ``width`` pixels wide, ``columns`` to a row. The frames are loaded one at a time and shrunk at
    once, so a sheet of large frames holds one of them in memory, not twelve."""
    picked = [paths[int(round(i))] for i in np.linspace(0, len(paths) - 1, min(tiles, len(paths)))]
    rows = int(math.ceil(len(picked) / columns))
    sheet, height = None, None
    for index, path in enumerate(picked):
        pixels = _pixels(path)
        if sheet is None:
            height = max(1, int(round(width * pixels.shape[0] / pixels.shape[1])))
            sheet = np.empty((rows * height, columns * width, 4), dtype=np.float32)
            sheet[...] = (0.05, 0.05, 0.06, 1.0)  # the empty tiles as a dark background
        row, column = divmod(index, columns)
        top = (rows - 1 - row) * height  # Blender's pixel rows run bottom up
        sheet[top:top + height, column * width:(column + 1) * width] = _resized(pixels, height, width)
        del pixels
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
        if not (width and height):  # a PNG whose header and chunks are whole but whose data is not
            raise PipelineError(f"{path}: Blender cannot read this PNG's pixels")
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
