"""Per frame, each garment's joint rotations, distances, ratios and key values as JSON lines."""
import json

import bpy

from ...core import coverage
from .. import garment as garment_model
from .. import interrupts
from ..drive import pose_reading, runtime
from .errors import Progress


def frame_record(garment, database, frame, depsgraph):
    """One garment's record at the current frame (the scene is at ``frame``)."""
    rig = garment_model.armature_of(garment)
    evaluated = rig.evaluated_get(depsgraph) if rig else None
    rotations = {j.name: (pose_reading.local_rotation(evaluated, j.bone) if evaluated else None) for j in database.joints}
    known = {k: v for k, v in rotations.items() if v is not None}
    evaluation = database.evaluate({j.name: known.get(j.name, (1.0, 0.0, 0.0, 0.0)) for j in database.joints})
    keys = garment.data.shape_keys.key_blocks
    return {
        "garment": garment.name,
        "frame": frame,
        "joints": {j.name: {"bone": j.bone, "rotation_wxyz": list(rotations[j.name]) if rotations[j.name] else None,
                            "nearest_example_deg": _nearest(rotations[j.name], database, j.name)}
                   for j in database.joints},
        "targets": {t.name: {"joint": t.joint, "distance": float(d), "ratio": float(r)}
                    for t, d, r in zip(database.targets, evaluation.distances, evaluation.ratios)},
        # A key that is gone (deleted by hand, or cut by an old name limit) has no value: None.
        "keys": {t.name: (keys[t.name].value if t.name in keys else None) for t in database.targets},
        "warnings": runtime.status(garment),
    }


def _nearest(rotation, database, joint):
    """Degrees between where the joint's bone points and where it points in its nearest example."""
    examples = coverage.examples_of(database.targets, joint, database.mode)
    if rotation is None or not examples:
        return None
    return round(float(coverage.nearest([rotation], examples)[0][0]), 4)


def evaluate(scene, garments, start, end, step, out):
    """Write a header per garment, then a record per garment and frame, to the text stream ``out``.
    Ctrl-C stops after a whole frame's records (``interrupts``)."""
    databases = {garment.name: garment_model.database_of(garment) for garment in garments}
    for garment in garments:
        header = {"garment": garment.name, "frames": [start, end], "database": databases[garment.name].describe()}
        out.write(json.dumps(header) + "\n")
    frames = range(start, end + 1, step)
    progress = Progress("evaluate frame", len(frames))
    with interrupts.watch():
        for done, frame in enumerate(frames):
            scene.frame_set(frame)
            interrupts.check()
            depsgraph = bpy.context.evaluated_depsgraph_get()
            for garment in garments:
                out.write(json.dumps(frame_record(garment, databases[garment.name], frame, depsgraph)) + "\n")
            progress(done + 1)
