"""Blender glue: properties, operators, panel and handlers, registered together."""
import atexit

import bpy

from . import handlers, operators, panel, properties, runtime

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(
    properties.classes + operators.classes + panel.classes
)


def register():
    _register_classes()
    properties.register_properties()
    panel.register_ui()
    operators.register_menus()
    handlers.register_handlers()
    runtime.invalidate()
    if _running_as_python_module():
        atexit.register(_unregister_at_exit)


def unregister():
    atexit.unregister(_unregister_at_exit)
    handlers.unregister_handlers()
    operators.unregister_menus()
    panel.unregister_ui()
    properties.unregister_properties()
    _unregister_classes()
    runtime.invalidate()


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
