"""How near a database of the sample kimono comes to simulated shapes it has not seen, per mode.

The work, and the options (``--help``), are in ``kimono_lab/database_accuracy.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import database_accuracy  # noqa: E402

if __name__ == "__main__":
    exit_process(database_accuracy.main())
