"""Popping and body penetration of the sample kimono over smooth motions, per way of shaping it.

    python scripts/fidelity_motion.py [--out bench/motion.json] [--plot docs/penetration.png]

The work is ``kimono_lab.fidelity_motion``; ``--help`` lists the options.
"""
from kimono_addon.blender import cli
from kimono_lab import fidelity_motion

if __name__ == "__main__":
    cli.exit_process(fidelity_motion.main())
