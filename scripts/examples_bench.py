"""Seconds per example of Simulate Examples on the sample kimono, from rest and from the nearest example.

The work, and the options (``--help``), are in ``kimono_lab/examples_bench.py``.
"""
from kimono_addon.blender import cli
from kimono_lab import examples_bench

if __name__ == "__main__":
    cli.exit_process(examples_bench.main())
