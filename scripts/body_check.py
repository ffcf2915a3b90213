"""The sample body with its joints smoothed against the body skinned alone: a frame's cost and
how it holds the arm, into bench/body.json.

The work, and the options (``--help``), are in ``kimono_lab/body_check.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import body_check  # noqa: E402

if __name__ == "__main__":
    exit_process(body_check.main())
