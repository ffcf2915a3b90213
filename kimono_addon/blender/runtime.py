"""Per-session state: compiled databases, the garments' status messages, and the per-frame drive.

Nothing here is saved: it is rebuilt from ``Object.kimono`` whenever settings change, a file
loads or undo runs.
"""
import logging
from dataclasses import dataclass, field

import numpy as np

from ..core.database import Database, Joint, Target
from . import pose_reading

log = logging.getLogger("kimono_addon")

# Ratios that differ from the key values by no more than this are not written: a write makes
# Blender evaluate the garment again, and float32 key values cannot hold finer steps anyway.
WRITE_TOLERANCE = 1e-7
SMALL_DATABASE = 48  # targets up to which the per-frame evaluation runs in plain Python

_generation = 0
_compiled = {}  # garment session_uid -> Compiled
_status = {}  # garment name -> list of messages shown in the panel
_logged = set()
writes = 0  # key-value writes this session (each makes Blender evaluate the garment again)


def invalidate():
    """Settings changed somewhere: recompile every garment's database on next use."""
    global _generation
    _generation += 1
    _compiled.clear()


@dataclass
class Compiled:
    generation: int
    database: Database
    key_indices: np.ndarray  # index into key_blocks of each target, in database order
    key_count: int
    joint_bones: dict  # joint name -> bone name
    problems: list = field(default_factory=list)
    descendants: dict = field(default_factory=dict)  # bone name -> names of the bones below it
    last: tuple = None  # (rotations, key values) of the last drive, to skip an unchanged frame

    def below(self, armature, bone):
        names = self.descendants.get(bone)
        if names is None:
            names = self.descendants[bone] = pose_reading.descendant_names(armature, bone)
        return names


def report(garment, message):
    """Show ``message`` in the garment's panel and log it once per session."""
    messages = _status.setdefault(garment.name, [])
    if message not in messages:
        messages.append(message)
    if (garment.name, message) not in _logged:
        _logged.add((garment.name, message))
        log.warning("%s: %s", garment.name, message)


def status(garment):
    return list(_status.get(garment.name, ()))


def is_driven(obj):
    settings = obj.kimono
    return obj.type == "MESH" and settings.enabled and settings.backend == "handler" and len(settings.targets) > 0


def database_of(garment):
    """Build the garment's ``Database`` from its saved settings (raises ValueError when they are inconsistent)."""
    settings = garment.kimono
    joints = [Joint(j.name, j.bone, j.threshold, j.region) for j in settings.joints]
    targets = [Target(t.name, t.joint, tuple(t.rotation)) for t in settings.targets]
    return Database(joints, targets, settings.mode, settings.fallback)


def compiled(garment):
    uid = garment.session_uid
    entry = _compiled.get(uid)
    if entry is not None and entry.generation == _generation:
        return entry
    _status.pop(garment.name, None)
    try:
        database = database_of(garment)
    except ValueError as error:
        report(garment, str(error))
        return None
    key = garment.data.shape_keys
    names = [t.name for t in database.targets]
    if key is None:
        report(garment, "the garment has no shape keys: import targets first")
        return None
    missing = [n for n in names if n not in key.key_blocks]
    if missing:
        report(garment, f"shape keys missing for targets: {', '.join(missing)}")
        return None
    indices = np.array([key.key_blocks.find(n) for n in names], dtype=int)
    entry = Compiled(_generation, database, indices, len(key.key_blocks), {j.name: j.bone for j in database.joints})
    _compiled[uid] = entry
    return entry


def drive(garment, rotations):
    """Write the blend ratios for ``rotations`` (joint -> wxyz) into the garment's shape keys.

    Joints missing from ``rotations`` keep their keys as they are. Returns the Evaluation, or
    None when nothing could be computed.
    """
    entry = compiled(garment)
    if entry is None:
        return None
    known = {name: q for name, q in rotations.items() if q is not None}
    if not known:
        return None
    key = garment.data.shape_keys
    values = np.empty(len(key.key_blocks), dtype=np.float32)
    key.key_blocks.foreach_get("value", values)
    # The post handler after a correct prediction: same rotations, keys as written. Nothing to do.
    last = entry.last
    if last is not None and last[0] == known and np.array_equal(last[1], values):
        return last[2]
    full = {j.name: known.get(j.name, (1.0, 0.0, 0.0, 0.0)) for j in entry.database.joints}
    database = entry.database
    # Plain Python beats numpy's per-call overhead on small databases (tests/core/test_core_database_small.py).
    evaluation = (database.evaluate_small if len(database.targets) <= SMALL_DATABASE else database.evaluate)(full)
    wanted = values.copy()
    if len(known) == len(entry.joint_bones):
        wanted[entry.key_indices] = evaluation.ratios
    else:
        use = np.array([t.joint in known for t in entry.database.targets])
        wanted[entry.key_indices[use]] = evaluation.ratios[use]
    if np.max(np.abs(wanted - values), initial=0.0) > WRITE_TOLERANCE:
        _widen_sliders(key, entry.key_indices, evaluation.ratios)
        key.key_blocks.foreach_set("value", wanted)
        key.update_tag()
        global writes
        writes += 1
        key.key_blocks.foreach_get("value", wanted)  # as stored (float32, slider limits)
    entry.last = (known, wanted, evaluation)
    return evaluation


def _widen_sliders(key, indices, ratios):
    # Smooth or RBF-like ratios may leave [0, 1]; a slider range clamps the value, so widen it.
    if ratios.min(initial=0.0) >= 0.0 and ratios.max(initial=1.0) <= 1.0:
        return
    for index, ratio in zip(indices, ratios):
        block = key.key_blocks[int(index)]
        block.slider_min = min(block.slider_min, float(np.floor(ratio)))
        block.slider_max = max(block.slider_max, float(np.ceil(ratio)))


def drive_from_pose(garment, depsgraph):
    """Read the evaluated armature in ``depsgraph`` and drive the garment from it."""
    entry = compiled(garment)
    if entry is None:
        return None
    armature = garment.kimono.armature
    if armature is None:
        report(garment, "no armature is set: choose the armature that drives this garment")
        return None
    rotations = {}
    evaluated = armature.evaluated_get(depsgraph)
    for joint, bone in entry.joint_bones.items():
        rotation = pose_reading.local_rotation(evaluated, bone, entry.below(armature, bone))
        if rotation is None:
            report(garment, f"bone {bone!r} of joint {joint} is not in armature {armature.name!r}")
        rotations[joint] = rotation
    return drive(garment, rotations)
