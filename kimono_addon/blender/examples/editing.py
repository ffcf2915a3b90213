"""Editing a garment's database in place: remove, rename, set an example's rotation. Each edit
takes the drivers of both backends off first (they name the keys), and both build them again
on the next frame, so Mirror, Bake and both backends keep working after it."""
import bpy

from ...core import quaternion as qn
from ..drive import key_relay, native_backend, runtime
from . import capture


def example(garment, name):
    target = garment.kimono.targets.get(name)
    if target is None:
        raise capture.ExampleFailure(f"garment {garment.name!r} has no example named {name!r}")
    return target


def _release(garment):
    key_relay.remove(garment)
    if native_backend.is_compiled(garment) or garment.kimono.backend == "drivers":
        native_backend.remove(garment)


def _changed(garment):
    runtime.invalidate()
    native_backend.mark_stale(garment)
    garment.update_tag()


def remove_example(garment, name):
    """Remove the example ``name``: its shape key and its entry."""
    settings = garment.kimono
    index = settings.targets.find(example(garment, name).name)
    _release(garment)
    key = garment.data.shape_keys
    block_index = key.key_blocks.find(name) if key is not None else -1
    if block_index >= 0:
        # The operator, not Object.shape_key_remove: the latter crashes Blender 4.5 and 5.0 at the
        # next update when the Key has drivers with variables (see the manual, Known issues).
        garment.active_shape_key_index = block_index
        with bpy.context.temp_override(object=garment, active_object=garment):
            bpy.ops.object.shape_key_remove()
    settings.targets.remove(index)
    _changed(garment)


def rename_example(garment, name, new_name):
    capture.check_name(new_name)
    target = example(garment, name)
    if new_name == name:
        return
    key = garment.data.shape_keys
    if new_name in garment.kimono.targets or (key is not None and new_name in key.key_blocks):
        raise capture.ExampleFailure(f"garment {garment.name!r} has an example or shape key named {new_name!r} already")
    _release(garment)
    if key is not None and name in key.key_blocks:
        key.key_blocks[name].name = new_name
    target.name = new_name
    _changed(garment)


def set_rotation(garment, name, rotation):
    """The example ``name`` stands for ``rotation`` (w, x, y, z) from now on."""
    target = example(garment, name)
    target.rotation = tuple(qn.as_unit(rotation))
    _changed(garment)
