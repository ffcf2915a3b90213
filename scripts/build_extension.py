"""Build and validate the installable extension zip (``make extension``), without a Blender binary:

The work, and the options (``--help``), are in ``kimono_lab/extension.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import extension  # noqa: E402

if __name__ == "__main__":
    extension.main()
