"""The what-if of a body guard searched part by part: how deep the garment still goes into the
body, and what a frame costs.

The work, and the options (``--help``), are in ``kimono_lab/guard_parts_check.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import guard_parts_check

if __name__ == "__main__":
    cli.exit_process(guard_parts_check.main())
