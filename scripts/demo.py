"""The main job: a kimono's sleeves following a T-pose -> A-pose arm motion, rendered, beside
skinning alone and Blender's cloth simulation, and the same kimono driven by motion capture.

    python scripts/demo.py [--out-dir out/demo] [--engine CYCLES] [--resolution 480x360] ...

The work is ``kimono_lab.demo``; ``--help`` lists the options.
"""
from kimono_lab import demo

if __name__ == "__main__":
    demo.main()
