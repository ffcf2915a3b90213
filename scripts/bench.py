"""How close the add-on comes to the fastest way Blender can show the same shapes.

The work, and the options (``--help``), are in ``kimono_lab/bench.py``.
"""
from kimono_lab import bench

if __name__ == "__main__":
    bench.main()
