"""Baking the live ratios into keyframes on the key values, and removing them again."""
import re

from .. import compat, interrupts
from .. import garment as garment_model

_VALUE_PATH = re.compile(r'^key_blocks\["(.*)"\]\.value$')


def bake(context, garment, frame_start, frame_end, step=1, progress=None):
    """Set every frame, let the handlers drive the keys, and keyframe the values.

    Afterwards live driving is switched off, so the F-curves play back as baked (also without
    the add-on). Returns the number of frames baked. Ctrl-C in a command (``interrupts``)
    stops it between frames, nothing keyframed.
    """
    scene = context.scene
    key = garment.data.shape_keys
    names = garment_model.target_names(garment)
    if key is None or not names:
        raise ValueError(f"{garment.name!r} has no targets to bake")
    clear(garment, keep_live=True)
    original_frame = scene.frame_current, scene.frame_subframe
    frames = list(range(frame_start, frame_end + 1, step))
    garment_model.configure(garment, enabled=True)
    played = []
    try:
        for done, frame in enumerate(frames):
            scene.frame_set(frame)
            interrupts.check()  # after the frame, outside its handlers (where Blender would swallow it)
            played.append([key.key_blocks[name].value for name in names])
            if progress:
                progress(done + 1, len(frames))
    finally:
        garment_model.configure(garment, enabled=False)  # also frees the keys of the handler's drivers
    # Keyframed once live driving is off: a key value with a driver cannot take keyframes.
    for frame, values in zip(frames, played):
        for name, value in zip(names, values):
            block = key.key_blocks[name]
            block.value = value
            block.keyframe_insert("value", frame=frame)
    scene.frame_set(original_frame[0], subframe=original_frame[1])
    return len(frames)


def baked_fcurves(garment):
    key = garment.data.shape_keys
    if key is None:
        return []
    names = set(garment_model.target_names(garment))
    curves = compat.action_fcurves(key.animation_data)
    return [c for c in curves or () if (m := _VALUE_PATH.match(c.data_path)) and m.group(1) in names]


def clear(garment, keep_live=False):
    """Remove the baked keyframes of the garment's targets and (unless ``keep_live``) drive live again."""
    key = garment.data.shape_keys
    removed = 0
    if key is not None:
        curves = compat.action_fcurves(key.animation_data)
        for curve in baked_fcurves(garment):
            curves.remove(curve)
            removed += 1
    if not keep_live:
        garment_model.configure(garment, enabled=True)
    garment_model.changed(garment)
    return removed
