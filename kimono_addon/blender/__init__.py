"""Blender glue: properties, operators, panel and handlers, registered together."""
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


def unregister():
    handlers.unregister_handlers()
    operators.unregister_menus()
    panel.unregister_ui()
    properties.unregister_properties()
    _unregister_classes()
    runtime.invalidate()
