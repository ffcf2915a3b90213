"""Popping on real motion: the largest change of the shape keys' offset per degree the joints turn.

The work, and the options (``--help``), are in ``kimono_lab/popping.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import popping  # noqa: E402

if __name__ == "__main__":
    exit_process(popping.main())
