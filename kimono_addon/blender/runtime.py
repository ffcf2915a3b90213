"""Per-session state: compiled databases, the garments' status messages, and the per-frame drive.

Nothing here is saved: it is rebuilt from ``Object.kimono`` whenever settings change, a file
loads or undo runs.
"""
import logging
from dataclasses import dataclass, field

import numpy as np

from ..core.database import Database, Joint, Target
from . import compat, pose_reading, ratio_drivers

log = logging.getLogger("kimono_addon")

# Ratios that differ from the key values by no more than this are not written: a write makes
# Blender evaluate the garment again, and float32 key values cannot hold finer steps anyway.
WRITE_TOLERANCE = 1e-7
SMALL_DATABASE = 48  # targets up to which the per-frame evaluation runs in plain Python

_generation = 0
_compiled = {}  # garment session_uid -> Compiled
_status = {}  # garment name -> list of messages shown in the panel
_logged = set()
_scene_garments = {}  # scene session_uid -> (generation, object count, names of its driven garments)
writes = 0  # key-value writes this session (each makes Blender evaluate the garment again)


def invalidate():
    """Settings changed somewhere: recompile every garment's database on next use."""
    global _generation
    _generation += 1
    _compiled.clear()
    _scene_garments.clear()


@dataclass
class Compiled:
    generation: int
    database: Database
    key_indices: np.ndarray  # index into key_blocks of each target, in database order
    key_count: int
    joint_bones: dict  # joint name -> bone name
    problems: list = field(default_factory=list)
    spline_below: dict = field(default_factory=dict)  # bone name -> pose_reading.spline_ik_below
    predictors: dict = None  # joint name -> pose_reading.Predictor, made on the first prediction
    predicted: tuple = None  # (frame, rotations) predicted by the pre handler, for the post handler
    last: tuple = None  # (rotations, key values as bytes, ratios) of the last drive, to skip an unchanged frame
    carried: bool = False  # the ratios reach the keys through ratio_drivers
    sent: list = None  # the ratios last handed to those drivers, in database order

    def __post_init__(self):
        self.values = np.empty(self.key_count, dtype=np.float32)  # the keys' values, read each frame
        self.key_list = self.key_indices.tolist()

    def spline_ik_below(self, armature, bone):
        below = self.spline_below.get(bone)
        if below is None:
            below = self.spline_below[bone] = pose_reading.spline_ik_below(armature, bone)
        return below

    def predictors_for(self, armature):
        if self.predictors is None:
            self.predictors = {joint: pose_reading.Predictor(bone, self.spline_ik_below(armature, bone))
                               for joint, bone in self.joint_bones.items()}
        return self.predictors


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


def driven_garments(scene):
    """The scene's garments driven by the handler (kept between frames: a scan of every object
    costs more than the rest of the frame in a large scene)."""
    objects = scene.objects
    count = len(objects)
    cached = _scene_garments.get(scene.session_uid)
    if cached is not None and cached[0] == _generation and cached[1] == count:
        garments = [objects.get(name) for name in cached[2]]
        if all(garment is not None and is_driven(garment) for garment in garments):
            return garments
    garments = [obj for obj in objects if is_driven(obj)]
    _scene_garments[scene.session_uid] = (_generation, count, [garment.name for garment in garments])
    return garments


def is_driven(obj):
    settings = obj.kimono
    return obj.type == "MESH" and settings.enabled and settings.backend == "handler" and len(settings.targets) > 0


def database_of(garment):
    """Build the garment's ``Database`` from its saved settings (raises ValueError when they are inconsistent)."""
    settings = garment.kimono
    joints = [Joint(j.name, j.bone, j.threshold, j.region, j.power) for j in settings.joints]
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
    if is_driven(garment):
        problem = ratio_drivers.ensure(garment, names)
        entry.carried = problem is None
        if problem:
            report(garment, problem)
    _compiled[uid] = entry
    return entry


def drive(garment, rotations):
    """Write the blend ratios for ``rotations`` (joint -> wxyz) into the garment's shape keys.

    Joints missing from ``rotations`` keep their keys as they are. Returns the ratios (database
    order), or None when nothing could be computed.
    """
    entry = compiled(garment)
    return None if entry is None else _drive(entry, garment, rotations)


def _drive(entry, garment, rotations):
    known = {name: q for name, q in rotations.items() if q is not None}
    if not known:
        return None
    key = garment.data.shape_keys
    if key is None or len(key.key_blocks) != entry.key_count:
        invalidate()  # shape keys added or removed: look the targets up again
        return None
    blocks = key.key_blocks
    if entry.carried:
        return _drive_carried(entry, garment, blocks, known)
    values = entry.values
    blocks.foreach_get("value", values)
    # The post handler after a correct prediction: same rotations, keys as written. Nothing to do.
    last = entry.last
    if last is not None and last[0] == known and last[1] == values.tobytes():
        return last[2]
    ratios = _ratios(entry, known)
    wanted = values.tolist()
    if _merge(known, entry.database.targets, ratios, wanted, entry.key_list):
        _widen_sliders(key, entry.key_indices, ratios)
        # Blender then copies the whole Key (every block's coordinates) to its evaluated copy.
        blocks.foreach_set("value", wanted)
        key.update_tag()
        global writes
        writes += 1
        blocks.foreach_get("value", values)  # as stored (float32, slider limits)
    entry.last = (known, values.tobytes(), ratios)
    return ratios


def _drive_carried(entry, garment, blocks, known):
    """``_drive`` through ``ratio_drivers``: the keys follow the array on the next evaluation."""
    last = entry.last
    if last is not None and last[0] == known:
        if _keys_show(entry, blocks, entry.sent):
            return last[2]
        # The drivers no longer carry the ratios (removed or muted by hand): set them up again.
        entry.carried = False
        invalidate()
        return _drive(entry, garment, known)
    ratios = _ratios(entry, known)
    first = entry.sent is None
    if first:  # start from the keys as they are, for joints not known yet
        blocks.foreach_get("value", entry.values)
        entry.sent = [entry.values[i].item() for i in entry.key_list]
    if _merge(known, entry.database.targets, ratios, entry.sent, range(len(entry.sent))) or first:
        _widen_sliders(garment.data.shape_keys, entry.key_indices, ratios)
        ratio_drivers.write(garment, entry.sent)
        global writes
        writes += 1
    entry.last = (known, None, ratios)
    return ratios


def _keys_show(entry, blocks, sent):
    """Do the target keys hold ``sent`` (to float32 rounding)?"""
    values = entry.values
    blocks.foreach_get("value", values)
    current = values.tolist()
    return all(abs(current[i] - r) <= 1e-6 for i, r in zip(entry.key_list, sent))


def _ratios(entry, known):
    database = entry.database
    full = known if len(known) == len(entry.joint_bones) else {
        j.name: known.get(j.name, (1.0, 0.0, 0.0, 0.0)) for j in database.joints}
    # Plain Python beats numpy's per-call overhead on small databases (tests/core/test_core_database_small.py).
    if len(database.targets) <= SMALL_DATABASE:
        return database.ratios_small(full)
    return database.evaluate(full).ratios.tolist()


def _merge(known, targets, ratios, values, indices):
    """Put the ratios of the known joints' targets into ``values`` at ``indices`` (one per
    target); True when any moved by more than the write tolerance."""
    changed = False
    for index, target, ratio in zip(indices, targets, ratios):
        if target.joint in known:
            changed = changed or abs(values[index] - ratio) > WRITE_TOLERANCE
            values[index] = ratio
    return changed


def drive_ahead(garment, frame):
    """Before Blender evaluates ``frame``: predict the joints from the armature's action and
    write their ratios, so one evaluation gives the right shape. Joints that something else
    moves (constraints, IK, NLA, drivers) are left to ``drive_after_frame``."""
    entry = compiled(garment)
    armature = garment.kimono.armature
    if entry is None or armature is None or not pose_reading.predictable(armature):
        return
    fcurves = compat.action_fcurves(armature.animation_data)
    if fcurves is None:
        return
    bones = armature.pose.bones
    rotations = {joint: predictor.rotation(bones, frame, fcurves)
                 for joint, predictor in entry.predictors_for(armature).items()}
    _drive(entry, garment, rotations)
    entry.predicted = (frame, rotations) if None not in rotations.values() else None


def drive_after_frame(garment, depsgraph, frame):
    """After Blender evaluated ``frame``: confirm the prediction, or drive from the evaluated pose."""
    entry = compiled(garment)
    if entry is None:
        return None
    predicted, entry.predicted = entry.predicted, None
    armature = garment.kimono.armature
    if predicted is not None and predicted[0] == frame and armature is not None:
        bones = armature.evaluated_get(depsgraph).pose.bones
        channels = {joint: bones.get(bone) for joint, bone in entry.joint_bones.items()}
        if all(b is not None and pose_reading.channel_rotation(b) == predicted[1][joint] for joint, b in channels.items()):
            # The pose is as predicted; the keys may not be (an animation on them, say).
            return _drive(entry, garment, predicted[1])
        entry.predictors = None  # something moved the bones besides the curves we read: look again
    return drive_from_pose(garment, depsgraph)


def _widen_sliders(key, indices, ratios):
    # Smooth or RBF-like ratios may leave [0, 1]; a slider range clamps the value, so widen it.
    if min(ratios, default=0.0) >= 0.0 and max(ratios, default=1.0) <= 1.0:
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
        rotation = pose_reading.local_rotation(evaluated, bone, entry.spline_ik_below(armature, bone))
        if rotation is None:
            report(garment, f"bone {bone!r} of joint {joint} is not in armature {armature.name!r}")
        rotations[joint] = rotation
    return drive(garment, rotations)
