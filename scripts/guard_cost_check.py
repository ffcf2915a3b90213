"""What bounds the cost of a body guard: a Shrinkwrap's frame against the posed body and
against a coarse cage of it, on few garment vertices and on all of them.

The work, and the options (``--help``), are in ``kimono_lab/guard_cost_check.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import guard_cost_check

if __name__ == "__main__":
    cli.exit_process(guard_cost_check.main())
