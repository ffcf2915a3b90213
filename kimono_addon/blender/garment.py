"""The garment model: the one place that finds garments, reads and writes a garment's add-on
data (``Object.kimono``: its joints, targets and settings) and its target shape keys, reads them
into a ``Database``, and says that they changed. No other module is to touch ``Object.kimono``
but ``properties``, which defines it (``tests/lab/test_garment_model.py`` checks); the tab draws
it from ``settings``.

Importing, mirroring, capturing, simulating and editing examples all write a target through
``write_targets``, so a target's shape key is made the same way whichever made it. Every write
here ends with ``changed(garment)``, and so do the settings' ``update=`` callbacks
(``properties``): the one signal that a garment's database may differ. What keeps something
derived from a garment's data (the handler's compiled databases, the drivers backend's
drivers) listens with ``on_change`` and keys it by the garment's ``session_uid`` (``key``),
which a rename does not change.
"""
from typing import NamedTuple

import bpy
import numpy as np

from ..core import coverage, skinning
from ..core.database import Database, Joint, Target
from . import scene_data
from .pipeline.errors import PipelineError

# The garment's own settings, besides its joints and targets (the guard's ways live on its modifiers).
SETTINGS = ("enabled", "armature", "mode", "fallback", "backend", "guard_viewport", "guard_render")

# A joint's settings that tune how it blends (besides its name, bone and region): what the
# importer takes from a manifest, Mirror copies to the other side and Export writes.
JOINT_TUNING = ("threshold", "power", "distance", "twist_weight")


class GarmentError(PipelineError):
    """A garment's data cannot be read or written as asked: one line naming what and why."""


# ---------------------------------------------------------------------------------------------
# The "changed" signal

_on_change = []
_on_release = []


def on_change(listener):
    """Have ``changed`` call ``listener(garment)`` (usable as a decorator). ``garment`` is the
    object whose data changed, or None when any garment's may have (a file loaded, an undo,
    bones added or re-parented)."""
    _on_change.append(listener)
    return listener


def on_release(listener):
    """Have ``listener(garment)`` called before a target's shape key is removed or renamed: what
    names the keys (both backends' drivers) lets go of them, to be made again on the next frame."""
    _on_release.append(listener)
    return listener


def changed(garment=None):
    """A garment's add-on data or target keys changed (None: any garment's): every cache
    derived from them is forgotten and rebuilt on next use."""
    for listener in _on_change:
        listener(garment)


def _release(garment):
    for listener in _on_release:
        listener(garment)


def key(obj):
    """What every per-garment cache is keyed by: the object's id for this session."""
    return obj.session_uid


# ---------------------------------------------------------------------------------------------
# Which garment?

def is_registered():
    """Whether every object has the add-on's data (``Object.kimono``, registered with the add-on)."""
    return hasattr(bpy.types.Object, "kimono")


def is_garment(obj):
    """A mesh object: a garment, maybe without joints or targets yet."""
    return obj is not None and obj.type == "MESH"


def has_joints(obj):
    return is_garment(obj) and len(obj.kimono.joints) > 0


def has_targets(obj):
    return is_garment(obj) and len(obj.kimono.targets) > 0


def is_driven(obj):
    """Driven by the handler backend: enabled, on that backend, with targets."""
    if obj.type != "MESH":
        return False
    settings = obj.kimono
    return settings.enabled and settings.backend == "handler" and len(settings.targets) > 0


def wants_drivers(obj):
    """To be driven by the drivers backend: enabled, on that backend, with targets."""
    settings = obj.kimono
    return obj.type == "MESH" and settings.backend == "drivers" and settings.enabled and len(settings.targets) > 0


def active(context):
    """The active object when it is a mesh, else None."""
    obj = context.object
    return obj if is_garment(obj) else None


def active_with_joints(context):
    """The active object when it is a garment with kimono joints (examples or not), else None."""
    obj = active(context)
    return obj if has_joints(obj) else None


def active_with_targets(context):
    """The active object when it is a garment holding kimono targets, else None (operator polls)."""
    obj = active(context)
    return obj if has_targets(obj) else None


def in_scene(scene, with_targets=True):
    """The scene's garments with targets (``with_targets``) or with joints."""
    test = has_targets if with_targets else has_joints
    return [obj for obj in scene.objects if test(obj)]


# ---------------------------------------------------------------------------------------------
# Reading

def settings(garment):
    """The garment's settings (``Object.kimono``) for the tab to draw with ``layout.prop``: each
    one's ``update=`` sends ``changed``. Code reads them with the functions below and writes
    them with ``configure``, ``set_joint``, ``tune_joint`` and the target functions."""
    return garment.kimono


def setting(garment, name):
    """One of the garment's ``SETTINGS`` as it is now (``configure`` sets them)."""
    return getattr(garment.kimono, _setting_name(name))


def _setting_name(name):
    if name not in SETTINGS:
        raise GarmentError(f"{name!r} is not a garment setting ({', '.join(SETTINGS)})")
    return name


def armature_of(obj):
    """The armature that drives the garment ``obj``, or None (not set yet)."""
    return obj.kimono.armature


def joints_of(garment):
    """The garment's joints in order, each with its ``name``, ``bone``, ``region`` and
    ``JOINT_TUNING``; ``.get(name)`` finds one. To read: ``set_joint`` and ``tune_joint`` write."""
    return garment.kimono.joints


def targets_of(garment):
    """The garment's targets in order, each with its ``name`` (its shape key's), ``joint``,
    ``rotation`` (w, x, y, z), ``space`` and ``source``; ``.get(name)`` finds one. To read: the
    target functions below write."""
    return garment.kimono.targets


def target_names(garment):
    """The names of the garment's targets (and of their shape keys), in order."""
    return [t.name for t in garment.kimono.targets]


def examples_of(garment, joint_name):
    """The joint's examples as ``core.coverage`` measures a pose against them, in the garment's mode."""
    return coverage.examples_of(garment.kimono.targets, joint_name, garment.kimono.mode)


def database_of(garment):
    """Build the garment's ``Database`` from its saved settings (raises ValueError when they are inconsistent)."""
    settings = garment.kimono
    joints = [Joint(j.name, j.bone, j.threshold, j.region, j.power, j.distance, j.twist_weight) for j in settings.joints]
    targets = [Target(t.name, t.joint, tuple(t.rotation)) for t in settings.targets]
    return Database(joints, targets, settings.mode, settings.fallback)


def missing_keys(garment, database):
    """The database's targets that have no shape key on ``garment`` (all of them without keys)."""
    shape_keys = garment.data.shape_keys
    return [t.name for t in database.targets if shape_keys is None or t.name not in shape_keys.key_blocks]


def missing_keys_message(missing):
    return f"shape keys missing for targets: {', '.join(missing)}"


def database_with_keys(garment):
    """``database_of``, refused when a target has no shape key."""
    database = database_of(garment)
    missing = missing_keys(garment, database)
    if missing:
        raise GarmentError(missing_keys_message(missing))
    return database


def taken_names(garment):
    """The names a new target may not take: its targets' and its shape keys'."""
    taken = {t.name for t in garment.kimono.targets}
    shape_keys = garment.data.shape_keys
    if shape_keys is not None:
        taken |= {b.name for b in shape_keys.key_blocks}
    return taken


# ---------------------------------------------------------------------------------------------
# Writing

def configure(garment, **settings):
    """Set any of the garment's ``SETTINGS``, in the order given."""
    for name, value in settings.items():
        setattr(garment.kimono, _setting_name(name), value)
    changed(garment)


def set_joint(garment, name, bone, region, **tuning):
    """Make the joint ``name``, or set an existing one: its bone, region and any of
    ``JOINT_TUNING`` given. Its settings."""
    joints = garment.kimono.joints
    joint = joints.get(name) or joints.add()
    joint.name, joint.bone, joint.region = name, bone, region
    for setting in JOINT_TUNING:
        if setting in tuning:
            setattr(joint, setting, tuning[setting])
    changed(garment)
    return joint


def tune_joint(garment, name, setting, value):
    """Set one of ``JOINT_TUNING`` of the joint ``name`` (the automatic fits)."""
    if setting not in JOINT_TUNING:
        raise GarmentError(f"{setting!r} is not a joint setting ({', '.join(JOINT_TUNING)})")
    setattr(garment.kimono.joints[name], setting, value)
    changed(garment)


def tuning_of(joint):
    """A joint's ``JOINT_TUNING`` settings as keyword arguments of ``set_joint``."""
    return {setting: getattr(joint, setting) for setting in JOINT_TUNING}


class TargetShape(NamedTuple):
    """One target as ``write_targets`` writes it: the shape key's rest-space positions (V, 3),
    and the entry's joint, rotation (w, x, y, z), the space it was authored in and its source."""
    name: str
    joint: str
    rotation: tuple
    positions: np.ndarray
    space: str = "posed"
    source: str = ""


def write_targets(garment, shapes):
    """Write each of ``shapes`` (``TargetShape``): its shape key, made or replaced, relative to
    the Basis (made when missing), limited to its joint's region (the joint must exist), the
    slider 0 to 1 and the value 0; and its entry in ``Object.kimono.targets``. The entries."""
    mesh = garment.data
    if mesh.shape_keys is None:
        garment.shape_key_add(name="Basis", from_mix=False)
    shape_keys = mesh.shape_keys
    settings = garment.kimono
    entries = []
    for shape in shapes:
        block = shape_keys.key_blocks.get(shape.name) or garment.shape_key_add(name=shape.name, from_mix=False)
        block.data.foreach_set("co", np.asarray(shape.positions, dtype=np.float32).ravel())
        block.relative_key = shape_keys.reference_key
        block.vertex_group = settings.joints[shape.joint].region
        block.slider_min, block.slider_max = 0.0, 1.0
        block.value = 0.0
        entry = settings.targets.get(shape.name) or settings.targets.add()
        entry.name, entry.joint, entry.rotation, entry.space = shape.name, shape.joint, tuple(shape.rotation), shape.space
        entry.source = shape.source
        entries.append(entry)
    mesh.update()
    changed(garment)
    return entries


def remove_target(garment, name):
    """Remove the target ``name``: its shape key and its entry."""
    settings = garment.kimono
    index = settings.targets.find(name)
    _release(garment)
    shape_keys = garment.data.shape_keys
    block_index = shape_keys.key_blocks.find(name) if shape_keys is not None else -1
    if block_index >= 0:
        # The operator, not Object.shape_key_remove: the latter crashes Blender 4.5 and 5.0 at the
        # next update when the Key has drivers with variables (see the manual, Known issues).
        garment.active_shape_key_index = block_index
        with bpy.context.temp_override(object=garment, active_object=garment):
            bpy.ops.object.shape_key_remove()
    if index >= 0:
        settings.targets.remove(index)
    _edited(garment)


def rename_target(garment, name, new_name):
    """Rename the target ``name`` and its shape key."""
    _release(garment)
    shape_keys = garment.data.shape_keys
    if shape_keys is not None and name in shape_keys.key_blocks:
        shape_keys.key_blocks[name].name = new_name
    garment.kimono.targets[name].name = new_name
    _edited(garment)


def set_rotation(garment, name, rotation):
    """The target ``name`` stands for ``rotation`` (w, x, y, z) from now on."""
    garment.kimono.targets[name].rotation = tuple(rotation)
    _edited(garment)


def _edited(garment):
    changed(garment)
    garment.update_tag()


# ---------------------------------------------------------------------------------------------
# The garment's skinning

def skinning_inverter(garment, modifier):
    """A function (pose, posed positions) -> rest positions for the garment's Armature modifier."""
    matrices = skinning_matrices(garment, modifier)

    def posed_to_rest(pose, positions):
        with np.errstate(all="ignore"):
            try:
                return skinning.unskin(positions, matrices(pose))
            except np.linalg.LinAlgError:
                return np.full_like(positions, np.nan)

    return posed_to_rest


def skinning_matrices(garment, modifier):
    """A function pose (bone -> w, x, y, z; other bones at rest) -> the per-vertex matrices
    (V, 4, 4) of the garment's Armature modifier at that pose, as Blender blends them."""
    rig = modifier.object
    names, parents, rest, deform = scene_data.bone_hierarchy(rig)
    if modifier.use_deform_preserve_volume:
        raise GarmentError(f"garment {garment.name!r}: its Armature modifier uses Preserve Volume (dual quaternions); "
                           "posed targets can only be inverted for linear-blend skinning: turn it off")
    deform_names = [n for n, d in zip(names, deform) if d]
    weights = np.zeros((len(garment.data.vertices), len(names)))
    weights[:, deform] = scene_data.group_weights(garment, deform_names)
    to_armature = scene_data.matrix(rig.matrix_world.inverted() @ garment.matrix_world)
    index = {n: i for i, n in enumerate(names)}

    def at_pose(pose):
        local = np.repeat(np.eye(4)[None], len(names), axis=0)
        for bone, rotation in pose.items():
            if bone in index:
                local[index[bone]] = skinning.rotation_matrix4(rotation)
        deformers = skinning.deform_matrices(rest, skinning.forward_kinematics(rest, parents, local), to_armature)
        return skinning.blend_matrices(weights, deformers)

    return at_pose
