"""Blender glue, by feature: ``garment`` (the garment model: the one writer of a garment's data,
and its ``changed`` signal), ``drive`` (how a frame is driven, both backends), ``guard`` (the body
guard), ``fit`` (automatic thresholds, powers, regions), ``targets`` (import, mirror, the tab's
operators), ``examples`` (making examples), ``retarget`` (motion from other skeletons), ``gltf``
(Export glTF), ``pipeline`` (what a user does, under every operator and command) and ``cli`` (the
command line); settings (``properties``) and the tab (``panel``). Registered together here.

Each module in ``MODULES`` may define ``classes`` (registered in order) and ``register_extra``
/ ``unregister_extra`` for what is not a class (properties on Blender types, menus, handlers).
"""
import atexit

import bpy

from . import cli, garment, panel, properties
from .drive import app_handlers
from .examples import operators as example_operators
from .fit import operators as fit_operators
from .gltf import operators as gltf_operators
from .guard import operators as guard_operators
from .retarget import ui as retarget_ui
from .targets import operators as target_operators

# Settings first (the operators and panels read them), the app handlers once all is in place.
MODULES = (properties, target_operators, example_operators, panel, app_handlers, retarget_ui, fit_operators,
           guard_operators, gltf_operators, cli)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(
    tuple(cls for module in MODULES for cls in getattr(module, "classes", ()))
)


def register():
    _register_classes()
    for module in MODULES:
        if hasattr(module, "register_extra"):
            module.register_extra()
    garment.changed()
    if _running_as_python_module():
        atexit.register(_unregister_at_exit)


def unregister():
    atexit.unregister(_unregister_at_exit)
    for module in reversed(MODULES):
        if hasattr(module, "unregister_extra"):
            module.unregister_extra()
    _unregister_classes()
    garment.changed()


def _running_as_python_module():
    # The bpy wheel has no Blender executable behind it.
    return bpy.app.background and not bpy.app.binary_path


def _unregister_at_exit():
    # The bpy 4.5 wheel hangs at interpreter exit while Python handlers or UI classes are still
    # registered (a deadlock in its own shutdown); our exit hook runs before bpy's and cleans up.
    try:
        unregister()
    except Exception:  # shutting down: nothing left to report to
        pass
