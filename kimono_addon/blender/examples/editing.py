"""Editing a garment's database in place: remove, rename, set an example's rotation. Each edit
takes the drivers of both backends off first (they name the keys), and both build them again
on the next frame, so Mirror, Bake and both backends keep working after it."""
from ...core import quaternion as qn
from .. import garment as garment_model
from . import capture


def example(garment, name):
    target = garment_model.targets_of(garment).get(name)
    if target is None:
        raise capture.ExampleFailure(f"garment {garment.name!r} has no example named {name!r}")
    return target


def remove_example(garment, name):
    """Remove the example ``name``: its shape key and its entry."""
    garment_model.remove_target(garment, example(garment, name).name)


def rename_example(garment, name, new_name):
    capture.check_name(new_name)
    example(garment, name)
    if new_name == name:
        return
    if new_name in garment_model.taken_names(garment):
        raise capture.ExampleFailure(f"garment {garment.name!r} has an example or shape key named {new_name!r} already")
    garment_model.rename_target(garment, name, new_name)


def set_rotation(garment, name, rotation):
    """The example ``name`` stands for ``rotation`` (w, x, y, z) from now on."""
    garment_model.set_rotation(garment, example(garment, name).name, tuple(qn.as_unit(rotation)))
