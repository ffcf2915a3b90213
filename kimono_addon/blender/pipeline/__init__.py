"""The steps the command line performs, as functions of the add-on: open a scene, load a garment
and an armature, import and retarget a motion, build, guard, evaluate, render and bake.

``kimono_addon.blender.cli`` parses arguments and calls these; the lab's measurements and the
demo call them too. Bad input raises ``PipelineError`` with one line that names the file or
item, and nothing is written.
"""
from .errors import PipelineError, Progress  # noqa: F401
