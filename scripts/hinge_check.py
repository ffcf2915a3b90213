"""Whether retargeted elbows bend about the target rig's own hinge: CMU 01_01 onto the sample rig,
the way the retarget did before the hinge was kept and the way it does now.

The work, and the options (``--help``), are in ``kimono_lab/hinge_check.py``.
"""
import os
import sys

# The checkout's packages, for any Python that has bpy: a Blender binary, a bpy wheel's venv.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from kimono_addon.blender.process import exit_process  # noqa: E402
from kimono_lab import hinge_check  # noqa: E402

if __name__ == "__main__":
    exit_process(hinge_check.main())
