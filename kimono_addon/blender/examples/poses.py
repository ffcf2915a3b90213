"""The poses Simulate Examples is asked for, read from the operator's or the command line's
settings: angles about an axis, a grid of bone directions, the current pose, or frames."""
import bpy

from ...core import example_poses
from .. import garment as garment_model
from . import capture

KINDS = ("ANGLES", "GRID", "CURRENT", "FRAMES")


def _numbers(text, what):
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise capture.ExampleFailure(f"{what} must be numbers separated by commas, got {text!r}") from None


def requested(garment, joint_name, kind, axis="X", angles="", grid_step=30.0, max_swing=180.0, twists="0",
              frames=(1, 1, 1)):
    """The rotations (w, x, y, z) asked for, in order."""
    joint = capture.joint_of(garment, joint_name)
    try:
        if kind == "ANGLES":
            return example_poses.about_axis(axis, _numbers(angles, "angles"))
        if kind == "GRID":
            return example_poses.swing_grid(grid_step, max_swing, _numbers(twists, "twists") or [0.0])
    except example_poses.PoseSpecError as error:
        raise capture.ExampleFailure(str(error)) from None
    scene = bpy.context.scene
    if kind == "CURRENT":
        return [capture.current_rotation(garment, joint, bpy.context.evaluated_depsgraph_get())]
    if kind == "FRAMES":
        start, end, step = frames
        count = len(range(start, end + 1, step))
        if count == 0 or count > example_poses.MAX_POSES:
            raise capture.ExampleFailure(f"frames {start}:{end}:{step}: give 1 to {example_poses.MAX_POSES} frames")
        current = scene.frame_current
        try:
            rotations = []
            for frame in range(start, end + 1, step):
                scene.frame_set(frame)
                rotations.append(capture.current_rotation(garment, joint, bpy.context.evaluated_depsgraph_get()))
            return rotations
        finally:
            scene.frame_set(current)
    raise capture.ExampleFailure(f"poses must be one of {', '.join(KINDS)}, got {kind!r}")


def planned(garment, joint_name, rotations, redo=False):
    """(name, rotation) for each pose, the examples that exist already left out unless ``redo``."""
    out, taken = [], set()
    existing = {t.name: tuple(t.rotation) for t in garment_model.targets_of(garment)}
    for rotation in rotations:
        name = example_poses.example_name(joint_name, rotation, taken)
        taken.add(name)
        if name in existing and not redo:
            continue
        out.append((name, rotation))
    return out
