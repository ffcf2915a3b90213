"""Every ``bpy.app.handlers`` function the add-on runs, for both backends, registered in one place.

The handler backend's (``python_backend``) drive the keys on frame changes and edits; the native
backend's (``native_backend``) rebuild a garment's drivers after its settings change. All are
persistent: they stay across file loads.
"""
import bpy

from . import native_backend, python_backend


def _handlers():
    app = bpy.app.handlers
    return (
        (app.frame_change_pre, python_backend.on_frame_change_pre),
        (app.frame_change_post, python_backend.on_frame_change_post),
        (app.depsgraph_update_post, python_backend.on_depsgraph_update_post),
        (app.load_post, python_backend.on_file_change),
        (app.undo_post, python_backend.on_file_change),
        (app.redo_post, python_backend.on_file_change),
        (app.depsgraph_update_post, native_backend.check_after_update),
        (app.frame_change_pre, native_backend.refresh_stale),
    )


def register_extra():
    for handler_list, function in _handlers():
        _remove(handler_list, function)
        handler_list.append(function)


def unregister_extra():
    for handler_list, function in _handlers():
        _remove(handler_list, function)


def _remove(handler_list, function):
    # Match by name too: a reloaded add-on's old functions are other objects with the same name.
    for existing in list(handler_list):
        if existing is function or (getattr(existing, "__name__", None) == function.__name__
                                    and getattr(existing, "__module__", None) == function.__module__):
            handler_list.remove(existing)
