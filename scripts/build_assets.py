"""Build the sample kimono assets (body, armature, kimono, 18 target shapes, validation
shapes, manifest, base.blend) deterministically with headless Blender (bpy wheel).

The work, and the options (``--help``), are in ``kimono_lab/build_assets.py``.
"""
from kimono_lab import build_assets

if __name__ == "__main__":
    build_assets.main()
