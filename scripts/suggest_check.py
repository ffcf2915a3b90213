"""Examples added by Suggest Next Pose against evenly spaced ones: error on held-out poses.

The work, and the options (``--help``), are in ``kimono_lab/suggest_check.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import suggest_check  # noqa: E402

if __name__ == "__main__":
    exit_process(suggest_check.main())
