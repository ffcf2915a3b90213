"""Build and validate the installable extension zip (``make extension``), without a Blender binary:

The work, and the options (``--help``), are in ``kimono_lab/extension.py``.
"""
from kimono_lab import extension

if __name__ == "__main__":
    extension.main()
