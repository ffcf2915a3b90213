"""How much a frame costs with each way of driving the keys, and whether it is on time.

The work, and the options (``--help``), are in ``kimono_lab/measure_handlers.py``.
"""
from kimono_lab import measure_handlers

if __name__ == "__main__":
    measure_handlers.main()
