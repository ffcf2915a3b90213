"""The web viewer measured on the sample kimono; see ``kimono_lab/web_check.py``."""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_lab import web_check  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(web_check.main())
