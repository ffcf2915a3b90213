"""Opening a scene and finding what the other steps work on: its driven garments, a frame range,
and output paths that may be written."""
import os

import bpy

from .errors import PipelineError


def ensure_registered():
    """Register the add-on unless it is (an installed extension, or registered before a factory
    start-up dropped it)."""
    if hasattr(bpy.types.Object, "kimono"):
        return
    from ... import register

    register()


def open_blend(path):
    """Open ``path``; with no path, the .blend Blender opened already."""
    if path:
        if not os.path.isfile(path):
            raise PipelineError(f"{path}: no such .blend file")
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))
    elif not bpy.data.filepath:
        raise PipelineError("give a .blend file (or open one: blender --background SCENE.blend --python ...)")


def driven_garments(name=None):
    """The scene's garments with targets (only the one called ``name``, when given)."""
    found = [o for o in bpy.context.scene.objects if o.type == "MESH" and len(o.kimono.targets)]
    if name:
        found = [o for o in found if o.name == name]
        if not found:
            raise PipelineError(f"no driven garment named {name!r} in the scene")
    if not found:
        raise PipelineError("the scene has no garment with kimono targets: run 'build' or import targets first")
    return found


def frame_range(text, scene):
    """``A:B`` or ``A:B:STEP`` -> (start, end, step); the scene's range when not given."""
    if not text:
        return scene.frame_start, scene.frame_end, 1
    try:
        parts = [int(v) for v in text.split(":")]
        start, end = parts[:2]
        step = parts[2] if len(parts) == 3 else 1
        if len(parts) not in (2, 3) or step < 1:
            raise ValueError
    except ValueError:
        raise PipelineError(f"--frames must look like A:B or A:B:STEP (e.g. 1:48), got {text!r}") from None
    if end < start:
        raise PipelineError(f"--frames {text}: the end is before the start")
    return start, end, step


def check_writable(path, overwrite):
    if os.path.exists(path) and not overwrite:
        raise PipelineError(f"{path} exists: pass --overwrite to replace it")
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
