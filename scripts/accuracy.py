"""Measured accuracy of every way of shaping the sample kimono, against cloth-simulated shapes.

    python scripts/accuracy.py [--out bench/accuracy.json] [--heatmap docs/accuracy_heatmap.png]

The work is ``kimono_lab.accuracy``; ``--help`` lists the options.
"""
from kimono_addon.blender import cli
from kimono_lab import accuracy

if __name__ == "__main__":
    cli.exit_process(accuracy.main())
