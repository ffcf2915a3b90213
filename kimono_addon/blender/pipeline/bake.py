"""Keyframing the ratios so that a .blend plays without the add-on."""
import sys

import bpy

from .. import interrupts
from ..drive import baking
from .errors import PipelineError, Progress
from .scene import check_writable, save_blend


def bake_garment(garment, start, end, step=1, progress=None):
    """Keyframe ``garment``'s ratios on frames ``start`` to ``end``, every ``step``-th (Bake
    Ratios); live driving is off after it. The number of frames baked."""
    if end < start:
        raise PipelineError(f"end frame {end} is before start frame {start}")
    return baking.bake(bpy.context, garment, start, end, step, progress=progress)


def clear_bake(garment):
    """Remove ``garment``'s baked keyframes and drive it live again; how many curves went."""
    return baking.clear(garment)


def bake_scene(garments, frames, out=None, overwrite=False):
    """Bake every garment over ``frames`` (start, end, step) and save to ``out`` (the open file
    only with ``overwrite``). The path written."""
    start, end, step = frames
    out = out or bpy.data.filepath
    if out == bpy.data.filepath and not overwrite:
        raise PipelineError("give --out for the baked file, or --overwrite to bake into the open file")
    check_writable(out, overwrite)
    with interrupts.watch():  # Ctrl-C stops a bake between frames and writes nothing
        for garment in garments:
            count = baking.bake(bpy.context, garment, start, end, step,
                                progress=Progress(f"bake {garment.name}", (end - start) // step + 1))
            print(f"baked {count} frames of {garment.name!r}", file=sys.stderr)
    save_blend(out)
    print(f"wrote {out}")
    return out
