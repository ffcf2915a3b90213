"""How close the add-on comes to the fastest way Blender can show the same shapes.

The work, and the options (``--help``), are in ``kimono_lab/bench.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import bench  # noqa: E402

if __name__ == "__main__":
    bench.main()
