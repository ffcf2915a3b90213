"""The body guard's methods side by side on the sample kimono: depth inside the body and vertex
steps, without the guard, with the fast one and with the exact one.

The work, and the options (``--help``), are in ``kimono_lab/guard_check.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import guard_check

if __name__ == "__main__":
    cli.exit_process(guard_check.main())
