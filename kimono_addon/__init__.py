"""Kimono shape keys: pose-driven example shapes for stiff garments.

The Blender glue is imported inside ``register`` so that ``kimono_addon.core`` (pure math) can
be imported and tested without Blender.
"""


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
