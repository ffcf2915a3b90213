"""Suggest Next Pose: over a motion, the frames where a joint is farthest from every example,
distinct from each other (``core.coverage.suggest``): where one more example helps most."""
import bpy

from ...core import coverage
from .. import garment as garment_model
from . import capture


def joint_rotations(garment, joint, frames):
    """The joint's rotation at each of ``frames`` (the scene is put back at its frame)."""
    scene = bpy.context.scene
    current = scene.frame_current
    rotations = []
    try:
        for frame in frames:
            scene.frame_set(frame)
            rotations.append(capture.current_rotation(garment, joint, bpy.context.evaluated_depsgraph_get()))
    finally:
        scene.frame_set(current)
    return rotations


def suggestions(garment, joint_name, frames, count=3, separation=15.0):
    """[(frame, degrees to the nearest example, rotation)], weakest first; degrees to the rest
    pose while the joint has no example."""
    joint = capture.joint_of(garment, joint_name)
    frames = list(frames)
    if not frames:
        raise capture.ExampleFailure("give a frame range with at least one frame")
    rotations = joint_rotations(garment, joint, frames)
    examples = garment_model.examples_of(garment, joint.name)
    distances = coverage.to_database(rotations, examples)
    picked = coverage.suggest(rotations, examples, count, separation)
    return [(frames[i], float(distances[i]), rotations[i]) for i in picked]
