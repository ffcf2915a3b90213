"""Opening a scene and finding what the other steps work on: its driven garments, a frame range,
and output paths that may be written."""
import os
from contextlib import contextmanager

import bpy

from ...core import paths
from .. import garment as garment_model
from .errors import PipelineError, blender_report


def ensure_registered():
    """Register the add-on unless it is (an installed extension, or registered before a factory
    start-up dropped it)."""
    if garment_model.is_registered():
        return
    from ... import register

    register()


def open_blend(path):
    """Open ``path``; with no path, the .blend Blender opened already."""
    if path:
        if not os.path.isfile(path):
            raise PipelineError(f"{path}: no such .blend file")
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))
        except RuntimeError as error:  # empty, truncated or not a .blend: Blender's report, one line
            raise PipelineError(f"{path}: cannot be opened as a .blend ({blender_report(error)})") from None
    elif not bpy.data.filepath:
        raise PipelineError("give a .blend file (or open one: blender --background SCENE.blend --python ...)")


def driven_garments(name=None):
    """The scene's garments with targets (only the one called ``name``, when given)."""
    found = garment_model.in_scene(bpy.context.scene, with_targets=True)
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
    if abs(start) > 10**9 or abs(end) > 10**9:
        raise PipelineError(f"--frames {text}: frame numbers must be within ±1,000,000,000")
    if (end - start) // step + 1 > MAX_FRAMES:
        raise PipelineError(f"--frames {text}: {(end - start) // step + 1:,} frames; at most {MAX_FRAMES:,} in one run")
    return start, end, step


MAX_FRAMES = 100_000  # about an hour at 24 fps: a range longer than any clip is a typo


def check_writable(path, overwrite):
    """``path`` may be written: it is no folder and no link, its name fits the file system, it
    exists only with ``overwrite``, and its folder (made if missing) takes new files. Checked
    before any work, so nothing runs for an output that would be refused at the end."""
    problem = paths.output_problem(path)
    if problem:
        raise PipelineError(problem)
    path = os.path.abspath(path)
    if os.path.isdir(path):
        raise PipelineError(f"{path} is a folder: give a file name")
    if os.path.exists(path) and not overwrite:
        raise PipelineError(f"{path} exists: pass --overwrite to replace it")
    folder = os.path.dirname(path)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise PipelineError(f"{path}: its folder cannot be made ({error.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise PipelineError(f"{path}: its folder {folder} cannot be written")


def partial_name(path, suffix=""):
    """Where ``path`` is written before it is complete: a hidden name in the same folder (ending
    in ``suffix``), renamed to ``path`` at the end, so an interrupted run never leaves a partial
    file under the final name."""
    folder, name = os.path.split(os.path.abspath(path))
    return os.path.join(folder, f".{name}.partial{suffix}")


@contextmanager
def written_whole(path, suffix=""):
    """The temporary path to write ``path`` to; renamed to ``path`` when the block ends normally,
    removed when it does not."""
    temporary = partial_name(path, suffix)
    try:
        yield temporary
        os.replace(temporary, os.path.abspath(path))
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def save_blend(path):
    """Save the open file to ``path`` whole (through ``written_whole``); Blender keeps the file it
    has open as it was named."""
    with written_whole(path, ".blend") as temporary:  # Blender saves a .blend under a .blend name
        bpy.ops.wm.save_as_mainfile(filepath=temporary, copy=True)
