"""The what-if behind a guard bound to the bones: how many of the garment vertices inside the
posed body a test in the body's rest pose finds.

The work, and the options (``--help``), are in ``kimono_lab/guard_unskin_check.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import guard_unskin_check

if __name__ == "__main__":
    cli.exit_process(guard_unskin_check.main())
