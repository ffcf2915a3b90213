"""The body guard's methods side by side on the sample kimono: depth inside the body and vertex
steps, without the guard, with the fast one and with the exact one.

The work, and the options (``--help``), are in ``kimono_lab/guard_check.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import guard_check  # noqa: E402

if __name__ == "__main__":
    exit_process(guard_check.main())
