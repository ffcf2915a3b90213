"""How close the add-on comes to the fastest way Blender can show the same shapes.

    python scripts/bench.py [--frames 48] [--repeats 5] [--cloth-frames 6] [--no-scaling]

The work is ``kimono_lab.bench``; ``--help`` lists the options.
"""
from kimono_lab import bench

if __name__ == "__main__":
    bench.main()
