"""Per-session state: compiled databases, the garments' status messages, and the per-frame drive.

Nothing here is saved: it is rebuilt from ``Object.kimono`` whenever ``garment.changed`` says
it changed (its settings, its target keys; a file loaded or an undo). ``observe`` and
``per_frame_functions`` are the measurements' way in (``kimono_lab.bench``, ``profile_handler``).
"""
import logging
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ...core.database import Database
from .. import compat
from .. import garment as garment_model
from . import key_relay, pose_reading

log = logging.getLogger("kimono_addon")

# Ratios that differ from the key values by no more than this are not written: a write makes
# Blender evaluate the garment again, and float32 key values cannot hold finer steps anyway.
WRITE_TOLERANCE = 1e-7
SMALL_DATABASE = 48  # targets up to which the per-frame evaluation runs in plain Python

# Every cache here is keyed by ``garment.key`` (an object's session_uid).
_generation = 0
_compiled = {}  # garment key -> Compiled
_status = {}  # garment key -> list of messages shown in the panel
_logged = set()  # (garment key, message) logged already
_scene_garments = {}  # scene session_uid -> (generation, object count, names of its driven garments)
_observers = []  # observe()'s callbacks


@garment_model.on_change
def _forget(garment):
    """A garment's settings or keys changed (None: any garment's): recompile every garment's
    database on next use; a garment the handler no longer drives gets its keys back."""
    global _generation
    _generation += 1
    _compiled.clear()
    _scene_garments.clear()
    if garment is not None and garment.type == "MESH" and not garment_model.is_driven(garment):
        key_relay.remove(garment)  # its drivers would hold the keys at the last ratios


@garment_model.on_release
def _let_go(garment):
    key_relay.remove(garment)


def observe(callback):
    """Have the drive call ``callback(garment, how)`` each time it writes a garment's key
    values: ``how`` is ``"keys"`` (set on the Key, which Blender then copies whole) or
    ``"relay"`` (handed to the key drivers, ``key_relay``). For measurements (``make bench``
    counts the writes: each makes Blender evaluate the garment again); with no observer a
    write costs one truth test more. Returns a function that takes the callback off again."""
    _observers.append(callback)
    return lambda: _observers.remove(callback)


def _observed(garment, how):
    for callback in _observers:
        callback(garment, how)


def per_frame_functions():
    """The functions a driven frame runs through, inner ones included, for a line profiler
    (``make profile``): kept here so that a change to how a frame is driven keeps the profile's
    list true."""
    from . import python_backend

    return (python_backend.on_frame_change_pre, python_backend.on_frame_change_post, driven_garments, drive_ahead,
            drive_after_frame, _drive, _drive_carried, _keys_show, _ratios, key_relay.write, pose_reading.predictable,
            pose_reading.Predictor.rotation, pose_reading.constrained, compat.action_fcurves, Database.ratios_small)


class Prediction(NamedTuple):
    """The joints' rotations the pre handler predicted for a frame, for the post handler to check."""
    frame: float
    rotations: dict


class LastDrive(NamedTuple):
    """What the last drive of a garment saw and wrote, to skip an unchanged frame."""
    rotations: dict
    values: bytes  # the key values after the write (None when the relay carries them)
    ratios: list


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
    predicted: Prediction = None
    last: LastDrive = None
    carried: bool = False  # the ratios reach the keys through key_relay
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
    uid = garment_model.key(garment)
    messages = _status.setdefault(uid, [])
    if message not in messages:
        messages.append(message)
    if (uid, message) not in _logged:
        _logged.add((uid, message))
        log.warning("%s: %s", garment.name, message)


def status(garment):
    return list(_status.get(garment_model.key(garment), ()))


def driven_garments(scene):
    """The scene's garments driven by the handler (kept between frames: a scan of every object
    costs more than the rest of the frame in a large scene)."""
    objects = scene.objects
    count = len(objects)
    cached = _scene_garments.get(scene.session_uid)
    if cached is not None and cached[0] == _generation and cached[1] == count:
        garments = [objects.get(name) for name in cached[2]]
        if all(garment is not None and garment_model.is_driven(garment) for garment in garments):
            return garments
    garments = [obj for obj in objects if garment_model.is_driven(obj)]
    _scene_garments[scene.session_uid] = (_generation, count, [garment.name for garment in garments])
    return garments


def compiled(garment):
    uid = garment_model.key(garment)
    entry = _compiled.get(uid)
    if entry is not None and entry.generation == _generation:
        return entry
    _status.pop(uid, None)
    try:
        database = garment_model.database_of(garment)
    except ValueError as error:
        report(garment, str(error))
        return None
    key = garment.data.shape_keys
    names = [t.name for t in database.targets]
    if key is None:
        report(garment, "the garment has no shape keys: import targets first")
        return None
    missing = garment_model.missing_keys(garment, database)
    if missing:
        report(garment, garment_model.missing_keys_message(missing))
        return None
    indices = np.array([key.key_blocks.find(n) for n in names], dtype=int)
    entry = Compiled(_generation, database, indices, len(key.key_blocks), {j.name: j.bone for j in database.joints})
    if garment_model.is_driven(garment):
        problem = key_relay.ensure(garment, names)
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
        garment_model.changed(garment)  # shape keys added or removed: look the targets up again
        return None
    blocks = key.key_blocks
    if entry.carried:
        return _drive_carried(entry, garment, blocks, known)
    values = entry.values
    blocks.foreach_get("value", values)
    # The post handler after a correct prediction: same rotations, keys as written. Nothing to do.
    last = entry.last
    if last is not None and last.rotations == known and last.values == values.tobytes():
        return last.ratios
    ratios = _ratios(entry, known)
    wanted = values.tolist()
    if _merge(known, entry.database.targets, ratios, wanted, entry.key_list):
        _widen_sliders(key, entry.key_indices, ratios)
        _write_keys(garment, key, wanted)
        blocks.foreach_get("value", values)  # as stored (float32, slider limits)
    entry.last = LastDrive(known, values.tobytes(), ratios)
    return ratios


def _drive_carried(entry, garment, blocks, known):
    """``_drive`` through ``key_relay``: the keys follow the array on the next evaluation."""
    last = entry.last
    if last is not None and last.rotations == known:
        if _keys_show(entry, blocks, entry.sent):
            return last.ratios
        # The drivers no longer carry the ratios (removed or muted by hand): set them up again.
        entry.carried = False
        garment_model.changed(garment)
        return _drive(entry, garment, known)
    ratios = _ratios(entry, known)
    first = entry.sent is None
    if first:  # start from the keys as they are, for joints not known yet
        blocks.foreach_get("value", entry.values)
        entry.sent = [entry.values[i].item() for i in entry.key_list]
    if _merge(known, entry.database.targets, ratios, entry.sent, range(len(entry.sent))) or first:
        _widen_sliders(garment.data.shape_keys, entry.key_indices, ratios)
        key_relay.write(garment, entry.sent)
        if _observers:
            _observed(garment, "relay")
    entry.last = LastDrive(known, None, ratios)
    return ratios


def _write_keys(garment, key, values):
    # Blender then copies the whole Key (every block's coordinates) to its evaluated copy.
    key.key_blocks.foreach_set("value", values)
    key.update_tag()
    if _observers:
        _observed(garment, "keys")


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
    armature = garment_model.armature_of(garment)
    if entry is None or armature is None or not pose_reading.predictable(armature):
        return
    fcurves = compat.action_fcurves(armature.animation_data)
    if fcurves is None:
        return
    bones = armature.pose.bones
    rotations = {joint: predictor.rotation(bones, frame, fcurves)
                 for joint, predictor in entry.predictors_for(armature).items()}
    _drive(entry, garment, rotations)
    entry.predicted = Prediction(frame, rotations) if None not in rotations.values() else None


def drive_after_frame(garment, depsgraph, frame):
    """After Blender evaluated ``frame``: confirm the prediction, or drive from the evaluated pose."""
    entry = compiled(garment)
    if entry is None:
        return None
    predicted, entry.predicted = entry.predicted, None
    armature = garment_model.armature_of(garment)
    if predicted is not None and predicted.frame == frame and armature is not None:
        bones = armature.evaluated_get(depsgraph).pose.bones
        channels = {joint: bones.get(bone) for joint, bone in entry.joint_bones.items()}
        if all(b is not None and pose_reading.channel_rotation(b) == predicted.rotations[joint]
               for joint, b in channels.items()):
            # The pose is as predicted; the keys may not be (an animation on them, say).
            return _drive(entry, garment, predicted.rotations)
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
    armature = garment_model.armature_of(garment)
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
