"""How much a frame costs with each way of driving the keys, and whether it is on time.

The work, and the options (``--help``), are in ``kimono_lab/measure_handlers.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import measure_handlers  # noqa: E402

if __name__ == "__main__":
    measure_handlers.main()
