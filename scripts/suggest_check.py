"""Examples added by Suggest Next Pose against evenly spaced ones: error on held-out poses.

The work, and the options (``--help``), are in ``kimono_lab/suggest_check.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import suggest_check

if __name__ == "__main__":
    cli.exit_process(suggest_check.main())
