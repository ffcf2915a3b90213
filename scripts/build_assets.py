"""Build the sample kimono assets (body, armature, kimono, 18 target shapes, validation
shapes, manifest, base.blend) deterministically with headless Blender (bpy wheel).

The work, and the options (``--help``), are in ``kimono_lab/build_assets.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import build_assets  # noqa: E402

if __name__ == "__main__":
    build_assets.main()
