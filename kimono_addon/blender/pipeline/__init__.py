"""What a user does, as functions of the add-on: the one API under the tab's operators and the
command line. Open a scene, load a garment and an armature, import, mirror and retarget, build,
guard and fit, make and edit examples, evaluate, render, bake and export.

Each operator and each command (``kimono_addon.blender.cli``) is one call into these, which
work through the garment model (``garment``) and the features' modules, never through the
add-on's own operators; the lab's measurements and the demo call them too. Bad input raises
``PipelineError`` (the garment model's ``GarmentError`` is one) with one line that names the
file or item, shown as it is; nothing is written. Long steps report through ``Progress``.
"""
from .errors import PipelineError, Progress  # noqa: F401
