"""The main job: a kimono's sleeves following a T-pose -> A-pose arm motion, rendered, beside
skinning alone and Blender's cloth simulation, and the same kimono driven by motion capture.

The work, and the options (``--help``), are in ``kimono_lab/demo.py``.
"""
from kimono_lab import demo

if __name__ == "__main__":
    demo.main()
