"""Popping and body penetration of the sample kimono over smooth motions, per way of shaping it.

The work, and the options (``--help``), are in ``kimono_lab/fidelity_motion.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import fidelity_motion

if __name__ == "__main__":
    cli.exit_process(fidelity_motion.main())
