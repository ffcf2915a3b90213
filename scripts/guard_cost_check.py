"""What bounds the cost of a body guard: a Shrinkwrap's frame against the posed body and
against a coarse cage of it, on few garment vertices and on all of them.

The work, and the options (``--help``), are in ``kimono_lab/guard_cost_check.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import guard_cost_check  # noqa: E402

if __name__ == "__main__":
    exit_process(guard_cost_check.main())
