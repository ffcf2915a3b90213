"""Where the handler's time goes, line by line, on the benchmark's sample kimono.

The work, and the options (``--help``), are in ``kimono_lab/profile_handler.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import profile_handler  # noqa: E402

if __name__ == "__main__":
    profile_handler.main()
