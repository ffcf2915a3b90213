"""Pure math and file parsing for the kimono add-on.

Nothing under ``core`` imports ``bpy`` or ``mathutils``: it runs and is tested with plain Python
and numpy, and the Blender glue in ``kimono_addon.blender`` calls into it.
"""
