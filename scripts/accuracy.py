"""Measured accuracy of every way of shaping the sample kimono, against cloth-simulated shapes.

The work, and the options (``--help``), are in ``kimono_lab/accuracy.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import accuracy

if __name__ == "__main__":
    cli.exit_process(accuracy.main())
