"""How well the sample kimono's examples cover real motion (per clip: joint-frames within 15 degrees of an example).

The work, and the options (``--help``), are in ``kimono_lab/coverage_report.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import coverage_report

if __name__ == "__main__":
    cli.exit_process(coverage_report.main())
