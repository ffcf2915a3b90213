"""The main job: a kimono's sleeves following a T-pose -> A-pose arm motion, rendered, beside
skinning alone and Blender's cloth simulation, and the same kimono driven by motion capture.

The work, and the options (``--help``), are in ``kimono_lab/demo.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import demo  # noqa: E402

if __name__ == "__main__":
    demo.main()
